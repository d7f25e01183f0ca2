//! The VDB reader on bad input: every truncation of small real files and thousands of
//! random byte flips give an error or a value, never a panic, a hang or a huge allocation.

mod common;

use common::*;
use gasvdb::Drand48;
use gasvdb::grid::{Grid, Transform};
use gasvdb::vdb::{self, Codec, Metadata, Storage, VdbError, VdbGrid};
use glam::IVec3;

/// Small files that still hold leaves, tiles, selection codes, half floats and codecs.
fn small_files() -> Vec<(String, Vec<u8>)> {
    small_grids()
        .into_iter()
        .map(|(l, g)| (l, vdb::to_bytes(&[g], &Metadata::new()).unwrap()))
        .collect()
}

fn small_grids() -> Vec<(String, VdbGrid)> {
    let mut out = Vec::new();
    for (codec, half) in [
        (Codec::Zip, false),
        (Codec::Blosc, true),
        (Codec::None, false),
    ] {
        let mut grid = Grid::new(Transform::uniform(0.1));
        for i in 0..30 {
            grid.tree.set(
                IVec3::new(i % 16, (i * 5) % 16, (i * 3) % 16),
                i as f32 * 0.1,
            );
        }
        grid.tree.set_with_state(IVec3::new(1, 1, 1), 0.7, false);
        grid.tree.set_tile(IVec3::new(16, 0, 0), 3, 0.5, true);
        let g = VdbGrid {
            name: "density".into(),
            metadata: Metadata::new(),
            grid,
            storage: Storage { codec, half },
        };
        out.push((format!("{codec:?}-{half}"), g));
    }
    out
}

#[test]
fn small_files_round_trip() {
    for (label, g) in small_grids() {
        let bytes = vdb::to_bytes(std::slice::from_ref(&g), &Metadata::new()).unwrap();
        let f = vdb::from_bytes(&bytes).unwrap_or_else(|e| panic!("{label}: {e}"));
        assert_eq!(f.grids.len(), 1);
        let back = &f.grid("density").unwrap().grid;
        let mut want = records(&g.grid);
        if g.storage.half {
            want.iter_mut()
                .for_each(|r| r.2 = gasvdb::vdb::round_to_half(r.2));
        }
        assert_same(&label, &records(back), &want);
        // The inactive non-background value survives (selection code 2).
        assert!(!back.tree.probe(IVec3::new(1, 1, 1)).1);
        assert!(
            (back.tree.get(IVec3::new(1, 1, 1)) - 0.7).abs() < 1e-3,
            "{label}"
        );
    }
}

#[test]
fn every_truncation_is_an_error() {
    for (label, bytes) in small_files() {
        for len in 0..bytes.len() {
            match vdb::from_bytes(&bytes[..len]) {
                Err(VdbError::Invalid { offset, .. }) => {
                    assert!(offset <= len as u64, "{label} at {len}: offset {offset}")
                }
                Err(e) => panic!("{label} truncated to {len}: unexpected error {e}"),
                Ok(_) => panic!("{label} truncated to {len} bytes was accepted"),
            }
        }
    }
}

#[test]
fn random_byte_flips_never_panic() {
    let mut rng = Drand48::seeded(2026);
    let mut errors = 0;
    let mut total = 0;
    for (_, bytes) in small_files() {
        for _ in 0..1500 {
            let mut b = bytes.clone();
            let flips = 1 + (rng.next_f64() * 4.0) as usize;
            for _ in 0..flips {
                let i = (rng.next_f64() * b.len() as f64) as usize;
                b[i] ^= 1 << ((rng.next_f64() * 8.0) as u32);
            }
            total += 1;
            if let Err(e) = vdb::from_bytes(&b) {
                errors += 1;
                assert!(!e.to_string().is_empty());
            }
        }
    }
    // Most flips land in values (still a valid file); many in structure.
    assert!(
        errors > total / 20,
        "{errors} of {total} flips were noticed"
    );
}

#[test]
fn errors_name_what_and_where() {
    let (_, bytes) = &small_files()[0];
    let mut b = bytes.clone();
    b[0] = 0;
    let e = vdb::from_bytes(&b).unwrap_err().to_string();
    assert!(e.contains("magic") && e.contains("byte 0"), "{e}");
    let mut b = bytes.clone();
    b[8] = 0xe1; // format 225
    let e = vdb::from_bytes(&b).unwrap_err();
    assert!(matches!(e, VdbError::Unsupported { .. }), "{e}");
    // A grid count far beyond the file.
    let grids_at = 57 + 4;
    let mut b = bytes.clone();
    b[grids_at..grids_at + 4].copy_from_slice(&i32::MAX.to_le_bytes());
    let e = vdb::from_bytes(&b).unwrap_err().to_string();
    assert!(e.contains("grid count"), "{e}");
    assert!(vdb::read_file(std::path::Path::new("/no/such.vdb")).is_err());
}

#[test]
fn duplicate_and_empty_names_are_refused() {
    let g = baked("steam-teacup", 16, Storage::default());
    assert!(matches!(
        vdb::to_bytes(&[g.clone(), g.clone()], &Metadata::new()),
        Err(VdbError::Write(_))
    ));
    let mut e = g;
    e.name.clear();
    assert!(vdb::to_bytes(&[e], &Metadata::new()).is_err());
}

#[test]
fn empty_grid_round_trips() {
    let g = VdbGrid {
        name: "density".into(),
        metadata: Metadata::new(),
        grid: Grid::new(Transform::uniform(0.5)),
        storage: Storage::default(),
    };
    let f = vdb::from_bytes(&vdb::to_bytes(&[g], &Metadata::new()).unwrap()).unwrap();
    assert_eq!(f.grid("density").unwrap().grid.stats().active_voxels, 0);
}

#[test]
fn origins_at_the_edge_of_the_index_range_are_refused_not_overflowed() {
    // A root child at x = 2147479552 (a multiple of 4096 next to i32::MAX).
    let mut grid = Grid::new(Transform::uniform(1.0));
    grid.tree.set(IVec3::new(5, 5, 5), 1.0);
    let g = VdbGrid {
        name: "density".into(),
        metadata: Metadata::new(),
        grid,
        storage: Storage {
            codec: Codec::None,
            half: false,
        },
    };
    let mut bytes = vdb::to_bytes(&[g], &Metadata::new()).unwrap();
    // Find the root child's origin (0, 0, 0) after "1 buffer, bg, 0 tiles, 1 child" and move it.
    let pattern: Vec<u8> = [
        1i32.to_le_bytes(),
        0f32.to_le_bytes(),
        0u32.to_le_bytes(),
        1u32.to_le_bytes(),
    ]
    .concat();
    let at = bytes
        .windows(pattern.len())
        .position(|w| w == pattern.as_slice())
        .unwrap()
        + pattern.len();
    bytes[at..at + 4].copy_from_slice(&(i32::MAX - 4095).to_le_bytes());
    assert!(vdb::from_bytes(&bytes).is_err());
}

#[test]
fn inflated_and_truncated_counts_never_panic_or_allocate_wildly() {
    // Every 32-bit word of each small file in turn set to huge, negative and off-by-one
    // values (counts of grids, metadata entries, strings, nodes, compressed sizes), and
    // every file cut after each such word: an error or a value, never a panic.
    let mut noticed = 0;
    let mut total = 0;
    for (_, bytes) in small_files() {
        for at in (0..bytes.len().saturating_sub(4)).step_by(1) {
            let word = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
            for v in [
                u32::MAX,
                0x7fff_ffff,
                0x8000_0000,
                word.wrapping_add(1),
                word << 8,
            ] {
                let mut b = bytes.clone();
                b[at..at + 4].copy_from_slice(&v.to_le_bytes());
                total += 1;
                if vdb::from_bytes(&b).is_err() {
                    noticed += 1;
                }
            }
            if at % 4 == 0 {
                let _ = vdb::from_bytes(&bytes[..at + 4]);
            }
        }
    }
    assert!(
        noticed > total / 10,
        "{noticed} of {total} inflations noticed"
    );
}
