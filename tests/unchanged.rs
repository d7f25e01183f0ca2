//! Shapes and paths changed nothing else: without `[shape]`, `[vessel]` or `path`, every
//! embedded preset of before bakes byte for byte as it did. The digests (FNV-1a, 64 bits)
//! are of the files gasvdb wrote at commit 1b7d0a3, the last before them, with the commands
//! below (and `--compression zip`, the default then; blosc is since issue 22); a change that
//! moves a byte of these files must say why and record them anew.
//!
//! Recorded anew for issue 29: the density grids carry `gasvdb:digest` (a digest of their
//! values, transform and gasvdb keys), so every density file moved; the sidecars, whose
//! tables are built from those values and carry no digest of them, kept the digests of
//! 1b7d0a3, which shows the values did not move.
//!
//! Recorded anew for issue 28: the sidecars' tables moved on purpose (sparse blocks, a
//! sun's lattice in light space, cubic cells, point-light sweeps from a dense copy); every
//! density file kept its digest, which shows the densities did not move.
//!
//! Recorded anew for issue 43: every sidecar moved (a point light's table is now lattices
//! in its perspective, one grid a face, and every shadow grid says its projection); every
//! density file kept its digest, which shows the densities did not move.
//!
//! Recorded anew for issue 46: a grid's `gasvdb:digest` leaves the preset's name out (a
//! gas saved under a name of its own bakes the grid of the same digest), so every density
//! file moved in its digest and in the file's UUID (a hash of its bytes), and nowhere else: the
//! files of the commit before (083dc2f) and of this one, with the UUID and the digests
//! blanked, are byte for byte the same for all 17 presets, stills and a frame each; every
//! sidecar kept its digest.
//!
//! Recorded anew for issue 34: the sidecars of the presets with surfaces (patchy-fog and
//! the steam's) moved, because a surface's shadow no longer marks the slots of a block
//! past the lattice's edge (which the file never stored, so their tables failed their own
//! digests when read back); every density file and every other sidecar kept its digest.

use std::path::Path;
use std::process::Command;

/// The embedded presets of before, each with its shadow tables at a small size.
const PRESETS: &[&str] = &[
    "basic-gas-pow1",
    "basic-gas-pow2",
    "basic-gas-pow3",
    "basic-gas-sine",
    "patchy-fog",
    "steam-plain",
    "steam-spherical",
    "steam-teacup",
    "smoke-column",
];

/// `bake NAME --resolution 40 --shadow-resolution 20`, and two frames of sequences.
const SMALL: &[(&str, u64)] = &[
    ("basic-gas-pow1.shadows.vdb", 0x034670b45b9dedb8),
    ("basic-gas-pow1.vdb", 0xb3cf1d8717d3d1b4),
    ("basic-gas-pow2.shadows.vdb", 0x55aeb4ac73a7e096),
    ("basic-gas-pow2.vdb", 0xc795d9f5ad22dd66),
    ("basic-gas-pow3.shadows.vdb", 0xbc7f23f32af006ec),
    ("basic-gas-pow3.vdb", 0xa2ff5944c461ca60),
    ("basic-gas-sine.shadows.vdb", 0x9908d3750c7c4479),
    ("basic-gas-sine.vdb", 0xad899f8aff9797ec),
    ("patchy-fog.shadows.vdb", 0x3c83016330429ccf),
    ("patchy-fog.vdb", 0x342c7a271a9e41cd),
    ("smoke-column.0007.vdb", 0x2d48c941b2875f6e),
    ("smoke-column.shadows.vdb", 0xee5fa731d00fca5a),
    ("smoke-column.vdb", 0x90ed54630c035e50),
    ("steam-plain.shadows.vdb", 0x6bb22650a98fb297),
    ("steam-plain.vdb", 0x10e9299c2400c4d0),
    ("steam-spherical.shadows.vdb", 0x28c0d9916244a527),
    ("steam-spherical.vdb", 0x67f68accf06274e9),
    ("steam-teacup.0004.shadows.vdb", 0xa720ae4479bf7f7a),
    ("steam-teacup.0004.vdb", 0x2f8b95e4a80e2d68),
    ("steam-teacup.shadows.vdb", 0xfdb4ca15e4117704),
    ("steam-teacup.vdb", 0xeaf6af6aedab6b6b),
];

/// `bake NAME --no-shadows` at each preset's own resolution.
const DEFAULT: &[(&str, u64)] = &[
    ("basic-gas-pow1.vdb", 0x7c0db96ac67d6205),
    ("basic-gas-pow2.vdb", 0x5c52a85b94a1e2bb),
    ("basic-gas-pow3.vdb", 0x42c63be62958cf21),
    ("basic-gas-sine.vdb", 0xd6b9ebfc8c77225b),
    ("patchy-fog.vdb", 0x47fa26c2796b8873),
    ("smoke-column.vdb", 0x2ec915e6e72a0f17),
    ("steam-plain.vdb", 0x8d3a4fbe8a099772),
    ("steam-spherical.vdb", 0x8d9b5e3837082c5d),
    ("steam-teacup.vdb", 0x884a79d58bc99720),
];

fn fnv(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn bake(dir: &Path, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_gasvdb"))
        .current_dir(dir)
        .arg("bake")
        .args(args)
        .args(["-q", "--force", "--compression", "zip"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn check(dir: &Path, expected: &[(&str, u64)]) -> Vec<String> {
    let mut changed = Vec::new();
    for (name, digest) in expected {
        let bytes = std::fs::read(dir.join(name)).unwrap_or_default();
        if fnv(&bytes) != *digest {
            changed.push(format!(
                "{}/{name}: {:016x}, was {digest:016x}",
                dir.file_name().unwrap_or_default().to_string_lossy(),
                fnv(&bytes)
            ));
        }
    }
    changed
}

#[test]
fn every_preset_of_before_bakes_byte_for_byte_as_before() {
    let dir = std::env::temp_dir().join(format!("gasvdb-unchanged-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("small")).unwrap();
    std::fs::create_dir_all(dir.join("default")).unwrap();
    let small = dir.join("small");
    for p in PRESETS {
        let out = format!("{p}.vdb");
        bake(
            &small,
            &[
                p,
                "-o",
                &out,
                "--resolution",
                "40",
                "--shadow-resolution",
                "20",
            ],
        );
        bake(&dir.join("default"), &[p, "-o", &out, "--no-shadows"]);
    }
    bake(
        &small,
        &[
            "steam-teacup",
            "-o",
            "steam-teacup.####.vdb",
            "--resolution",
            "40",
            "--shadow-resolution",
            "20",
            "--frames",
            "4-4",
        ],
    );
    bake(
        &small,
        &[
            "smoke-column",
            "-o",
            "smoke-column.####.vdb",
            "--resolution",
            "40",
            "--no-shadows",
            "--frames",
            "7-7",
        ],
    );
    let mut changed = check(&small, SMALL);
    changed.extend(check(&dir.join("default"), DEFAULT));
    assert!(
        changed.is_empty(),
        "files that changed:\n{}",
        changed.join("\n")
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The glowing presets: `bake NAME --resolution 40 --shadow-resolution 20`
/// and `bake NAME --resolution 40 --frames 3 --no-shadows`, recorded when they were made
/// (1f96644). A change that moves a byte of these (the flame, its temperature, the colour,
/// the soot or their tables) must say why and record them anew.
///
/// The candle recorded anew for issue 46: its preset is in metres now (every length a
/// quarter, the noise scale four times, extinction and blackbody intensity per metre four
/// times), so its files moved; its render is the same image (`gasvdb compare` of the old
/// preset's and the new one's: RMS 0.000 % in 8×8 bins).
///
/// The candle and the fire recorded anew for issue 46's one flame source: their
/// `[emission]` leaves the soot's `center` and `height` (and the fire's `radius`) out, so the preset
/// stored in each file, its bake id and its digests moved; every grid's values are the
/// same (read back with pyopenvdb, voxel for voxel, against 4c7bf10's files).
const GLOWING: &[(&str, u64)] = &[
    ("candle.0003.vdb", 0x1a0d06d313260b39),
    ("candle.shadows.vdb", 0x489ef23add50c2d0),
    ("candle.vdb", 0xa0d7ea7c94081dcf),
    ("coloured-fog.0003.vdb", 0xb14acfea609bd9bd),
    ("coloured-fog.shadows.vdb", 0x1779724c821290e5),
    ("coloured-fog.vdb", 0x62cbc114bbc0847b),
    ("fire-column.0003.vdb", 0x72bf93dd298cfcf6),
    ("fire-column.shadows.vdb", 0x56b4b5f5827c9629),
    ("fire-column.vdb", 0x36da5ac131199186),
];

#[test]
fn the_glowing_presets_bake_byte_for_byte_as_recorded() {
    let dir = std::env::temp_dir().join(format!("gasvdb-unchanged-glow-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for p in ["fire-column", "candle", "coloured-fog"] {
        let still = format!("{p}.vdb");
        bake(
            &dir,
            &[
                p,
                "-o",
                &still,
                "--resolution",
                "40",
                "--shadow-resolution",
                "20",
            ],
        );
        let frames = format!("{p}.####.vdb");
        bake(
            &dir,
            &[
                p,
                "-o",
                &frames,
                "--resolution",
                "40",
                "--frames",
                "3",
                "--no-shadows",
            ],
        );
    }
    let changed = check(&dir, GLOWING);
    assert!(changed.is_empty(), "moved:\n{}", changed.join("\n"));
    std::fs::remove_dir_all(&dir).ok();
}
