//! Shapes and paths changed nothing else: without `[shape]`, `[vessel]` or `path`, every
//! embedded preset of before bakes byte for byte as it did. The digests (FNV-1a, 64 bits)
//! are of the files gasvdb wrote at commit 1b7d0a3, the last before them, with the commands
//! below (and `--compression zip`, the default then; blosc is since issue 22); a change that
//! moves a byte of these files must say why and record them anew.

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
    ("basic-gas-pow1.shadows.vdb", 0xd84b9b63b042bc9c),
    ("basic-gas-pow1.vdb", 0x3f1039c4292e2476),
    ("basic-gas-pow2.shadows.vdb", 0x31a56bb2b7e9a776),
    ("basic-gas-pow2.vdb", 0x2cb3078efc8bd5f4),
    ("basic-gas-pow3.shadows.vdb", 0xa6b9d9da64b7c461),
    ("basic-gas-pow3.vdb", 0x28bbe618aa0b8e91),
    ("basic-gas-sine.shadows.vdb", 0xd6f13c59fa12d8a7),
    ("basic-gas-sine.vdb", 0x47fb37b4fe273537),
    ("patchy-fog.shadows.vdb", 0x3fba427f61e977b5),
    ("patchy-fog.vdb", 0xa4105583a278f05a),
    ("smoke-column.0007.vdb", 0x4f7fbdc830c31318),
    ("smoke-column.shadows.vdb", 0x972e193570f3da28),
    ("smoke-column.vdb", 0x1a06b5dd8a04e0a1),
    ("steam-plain.shadows.vdb", 0x8070b296748135ac),
    ("steam-plain.vdb", 0x876fc2a71f4b454a),
    ("steam-spherical.shadows.vdb", 0x0a2ce378cc83d9a3),
    ("steam-spherical.vdb", 0xc490f689d80f7675),
    ("steam-teacup.0004.shadows.vdb", 0x123b78314c2293b0),
    ("steam-teacup.0004.vdb", 0x917d688a059b5f64),
    ("steam-teacup.shadows.vdb", 0x658e0057f7dc48bc),
    ("steam-teacup.vdb", 0x7771e98b819ed66c),
];

/// `bake NAME --no-shadows` at each preset's own resolution.
const DEFAULT: &[(&str, u64)] = &[
    ("basic-gas-pow1.vdb", 0xab649d2b4425e166),
    ("basic-gas-pow2.vdb", 0x4f1798570b535317),
    ("basic-gas-pow3.vdb", 0x75cd5a9aff4a09bb),
    ("basic-gas-sine.vdb", 0x48ebe7856e52de99),
    ("patchy-fog.vdb", 0xf14198ba165df138),
    ("smoke-column.vdb", 0x20314c4c1c9649b7),
    ("steam-plain.vdb", 0xc62e7b1ce2b4674f),
    ("steam-spherical.vdb", 0x4089f2b3dee3afc6),
    ("steam-teacup.vdb", 0xc43079f6ec4a8bbb),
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

fn check(dir: &Path, expected: &[(&str, u64)]) {
    let mut changed = Vec::new();
    for (name, digest) in expected {
        let bytes = std::fs::read(dir.join(name)).unwrap_or_default();
        if fnv(&bytes) != *digest {
            changed.push(format!("{name}: {:016x}, was {digest:016x}", fnv(&bytes)));
        }
    }
    assert!(
        changed.is_empty(),
        "files that changed:\n{}",
        changed.join("\n")
    );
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
    check(&small, SMALL);
    check(&dir.join("default"), DEFAULT);
    std::fs::remove_dir_all(&dir).ok();
}
