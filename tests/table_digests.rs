//! Every fresh bake's shadow tables read back as they were written: the matrix of every
//! embedded preset × three resolutions (two small ones and the preset's own) × float/half
//! × 1/2 threads × still/sequence × sidecar/tables in the file. Each file is read as a
//! render reads it ([`RenderJob::from_input`]), and any warning fails the test; the two
//! thread counts write the same bytes; and one flipped value byte in a table is caught.

mod common;

use std::path::{Path, PathBuf};

use common::temp_dir;
use gasvdb::pipeline::{FramePattern, FrameRange, SequenceOptions, bake_sequence};
use gasvdb::prelude::*;
use gasvdb::vdb::Codec;

/// The resolutions of the matrix: two small ones (odd, so that lattices end mid-block)
/// and the preset's own.
fn resolutions(own: u32) -> [u32; 3] {
    [27, 45, own]
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
}

/// The warnings a render of `path` gives while reading it (tables, digests, values).
fn read_warnings(path: &Path) -> Vec<String> {
    let job = RenderJob::from_input(
        path.to_str().expect("utf-8 path"),
        &RenderOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    job.warnings
}

fn loaded(name: &str, resolution: u32) -> LoadedPreset {
    load_preset_with(
        name,
        &[Override::new(
            "grid.resolution",
            resolution.to_string(),
            "test",
        )],
    )
    .expect("preset")
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The sidecar of `path`.
fn sidecar(path: &Path) -> PathBuf {
    gasvdb::schema::sidecar_path(path)
}

#[test]
fn every_fresh_bake_reads_back_without_a_warning() {
    let dir = temp_dir("table-digests");
    let mut checked = 0usize;
    let mut failures = Vec::new();
    for (name, _) in gasvdb::preset::EMBEDDED {
        let own = load_preset(name)
            .expect("preset")
            .preset
            .grid
            .resolution
            .expect("a resolution");
        for resolution in resolutions(own) {
            let preset = loaded(name, resolution);
            for half in [false, true] {
                let options = BakeOptions {
                    storage: Storage {
                        half,
                        ..Storage::default()
                    },
                    ..BakeOptions::default()
                };
                let tag = format!("{name} at {resolution}{}", if half { " half" } else { "" });
                // Stills: each thread count, its sidecar and its tables in the file.
                let mut written: Vec<Vec<u8>> = Vec::new();
                for threads in [1, 2] {
                    let mut baked = pool(threads)
                        .install(|| bake_preset(&preset, &options, &()))
                        .unwrap_or_else(|e| panic!("{tag}: {e}"));
                    let mut files = Vec::new();
                    for in_file in [false, true] {
                        let path = dir.join(format!("still-{threads}-{in_file}.vdb"));
                        baked.shadows_in_file = in_file;
                        baked
                            .write(&path, &Default::default(), &())
                            .unwrap_or_else(|e| panic!("{tag}: {e}"));
                        let w = read_warnings(&path);
                        checked += 1;
                        if !w.is_empty() {
                            failures.push(format!(
                                "{tag}, {threads} thread(s), in file {in_file}: {w:?}"
                            ));
                        }
                        files.push(bytes(&path));
                        if !in_file && !baked.shadows.is_empty() {
                            files.push(bytes(&sidecar(&path)));
                        }
                    }
                    written.push(files.concat());
                }
                assert!(
                    written[0] == written[1],
                    "{tag}: 1 and 2 threads wrote different bytes"
                );
                // A sequence of two frames (frame 2's tables sized as frame 1's).
                for in_file in [false, true] {
                    let pattern = FramePattern::new(dir.join(format!("seq-{in_file}.####.vdb")));
                    let o = BakeOptions {
                        shadows_in_file: in_file,
                        ..options
                    };
                    let frames = FrameRange::new(1, 2, 1).expect("frames");
                    bake_sequence(
                        &preset,
                        &o,
                        &pattern,
                        &frames,
                        &SequenceOptions::default(),
                        &(),
                        &mut |_| {},
                    )
                    .unwrap_or_else(|e| panic!("{tag}: sequence: {e}"));
                    for f in 1..=2 {
                        let path = dir.join(format!("seq-{in_file}.{f:04}.vdb"));
                        let w = read_warnings(&path);
                        checked += 1;
                        if !w.is_empty() {
                            failures.push(format!("{tag}, frame {f}, in file {in_file}: {w:?}"));
                        }
                    }
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!("{checked} files read back");
    assert!(
        failures.is_empty(),
        "{} of {checked} fresh files warn when read back:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// One flipped byte of a stored table value (an uncompressed sidecar, so that the byte is
/// a value's and not a codec's) is caught by the digest, for every preset with lights.
#[test]
fn one_flipped_value_byte_is_caught() {
    let dir = temp_dir("table-digest-flip");
    for (name, _) in gasvdb::preset::EMBEDDED {
        let preset = loaded(name, 33);
        for half in [false, true] {
            let options = BakeOptions {
                storage: Storage {
                    half,
                    codec: Codec::None,
                },
                ..BakeOptions::default()
            };
            let baked = bake_preset(&preset, &options, &()).expect("bake");
            let Some(table) = baked.shadows.first() else {
                continue;
            };
            let path = dir.join("flip.vdb");
            baked.write(&path, &Default::default(), &()).expect("write");
            assert!(read_warnings(&path).is_empty(), "{name}: fresh bake warns");
            // The largest stored value of the first table, as stored (f32 or half bits).
            let mut largest = 0.0f32;
            for lattice in table.lattices() {
                lattice.for_each_block(|_, v| {
                    for &x in v {
                        if x < gasvdb::shadow::OPAQUE_PATH {
                            largest = largest.max(x);
                        }
                    }
                });
            }
            assert!(largest > 0.0, "{name}: a table of zeros");
            let stored: Vec<u8> = if half {
                half::f16::from_f32(largest)
                    .to_bits()
                    .to_le_bytes()
                    .to_vec()
            } else {
                largest.to_le_bytes().to_vec()
            };
            let side = sidecar(&path);
            let mut b = bytes(&side);
            let at = b
                .windows(stored.len())
                .position(|w| w == stored.as_slice())
                .unwrap_or_else(|| panic!("{name}: value {largest} not found in the sidecar"));
            // The value's lowest mantissa bit: a change of one unit in its last place.
            b[at] ^= 1;
            std::fs::write(&side, &b).expect("write");
            let w = read_warnings(&path);
            assert!(
                w.iter().any(|w| w.contains("table_digest")),
                "{name} (half {half}): a flipped value byte is not caught: {w:?}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
