//! Sharded bakes: `bake --shard K/N` parts joined by `merge` are byte for byte one bake,
//! the shards are balanced by work, and parts that do not belong together are refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gasvdb-shard-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(c: &mut Command) -> Output {
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{c:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn same_bytes(a: &Path, b: &Path) -> bool {
    std::fs::read(a).unwrap() == std::fs::read(b).unwrap()
}

/// Bakes `args` whole and in `n` shards, merges the shards (given in reverse order), and
/// checks that the merged file and its sidecar are the whole bake's bytes. Returns each
/// shard's evaluated voxels.
fn shards_merge_to_the_bake(dir: &Path, name: &str, n: u32, args: &[&str]) -> Vec<u64> {
    let single = dir.join(format!("{name}.vdb"));
    run(gasvdb()
        .arg("bake")
        .args(args)
        .arg("-q")
        .arg("-o")
        .arg(&single));
    let mut parts = Vec::new();
    let mut work = Vec::new();
    for k in 1..=n {
        let part = dir.join(format!("{name}.part{k}.vdb"));
        let o = run(gasvdb()
            .arg("bake")
            .args(args)
            .args(["--shard", &format!("{k}/{n}"), "--json", "-o"])
            .arg(&part));
        let json = String::from_utf8_lossy(&o.stdout).to_string();
        let evaluated = json
            .split("\"evaluated_voxels\":")
            .nth(1)
            .and_then(|s| s.trim().split([',', '\n', '}']).next())
            .and_then(|s| s.trim().parse::<u64>().ok())
            .unwrap_or_else(|| panic!("no evaluated_voxels in {json}"));
        work.push(evaluated);
        parts.push(part);
    }
    parts.reverse();
    let merged = dir.join(format!("{name}.merged.vdb"));
    run(gasvdb()
        .arg("merge")
        .args(&parts)
        .arg("-q")
        .arg("-o")
        .arg(&merged));
    assert!(same_bytes(&single, &merged), "{name}: merged file differs");
    let side = |p: &Path| {
        p.with_file_name(format!(
            "{}.shadows.vdb",
            p.file_stem().unwrap().to_string_lossy()
        ))
    };
    assert_eq!(
        side(&single).exists(),
        side(&merged).exists(),
        "{name}: sidecars"
    );
    if side(&single).exists() {
        assert!(
            same_bytes(&side(&single), &side(&merged)),
            "{name}: merged sidecar differs"
        );
    }
    work
}

#[test]
fn merged_shards_are_the_single_bake_byte_for_byte() {
    let dir = temp_dir("identity");
    for (name, n, args) in [
        ("steam", 3, &["steam-teacup"][..]),
        ("smoke", 4, &["smoke-column", "--resolution", "192"][..]),
        (
            "frame",
            2,
            &["smoke-column", "--resolution", "128", "--frames", "9"][..],
        ),
        (
            "half-zup",
            5,
            &["steam-plain", "--resolution", "64", "--half", "--up", "z"][..],
        ),
        (
            "in-file",
            2,
            &[
                "patchy-fog",
                "--resolution",
                "64",
                "--shadows-in-file",
                "--shadow-source",
                "model",
            ][..],
        ),
    ] {
        let work = shards_merge_to_the_bake(&dir, name, n, args);
        // Balanced by work: every shard within a leaf's 512 voxels of the mean.
        let mean = work.iter().sum::<u64>() as f64 / n as f64;
        eprintln!("{name}: evaluated voxels per shard {work:?}");
        for w in &work {
            assert!((*w as f64 - mean).abs() <= 512.0, "{name}: {work:?}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn parts_that_do_not_belong_together_are_refused() {
    let dir = temp_dir("refused");
    let part = |preset: &str, shard: &str, name: &str| {
        let p = dir.join(name);
        run(gasvdb()
            .args([
                "bake",
                preset,
                "--resolution",
                "32",
                "--shard",
                shard,
                "-q",
                "-o",
            ])
            .arg(&p));
        p
    };
    let a1 = part("steam-teacup", "1/3", "a1.vdb");
    let a2 = part("steam-teacup", "2/3", "a2.vdb");
    let a3 = part("steam-teacup", "3/3", "a3.vdb");
    let b2 = part("smoke-column", "2/3", "b2.vdb");
    let c2 = part("steam-teacup", "2/2", "c2.vdb");
    let whole = dir.join("whole.vdb");
    run(gasvdb()
        .args(["bake", "steam-teacup", "--resolution", "32", "-q", "-o"])
        .arg(&whole));
    let out = dir.join("out.vdb");
    for (parts, want) in [
        (vec![&a1, &a3], "missing shard 2/3"),
        (vec![&a1, &a2, &a2, &a3], "shard 2/3 is given twice"),
        (vec![&a1, &b2, &a3], "belongs to a different bake"),
        (vec![&a1, &c2, &a3], "different splits"),
        (vec![&a1, &whole], "not a part of a sharded bake"),
    ] {
        let o = gasvdb()
            .arg("merge")
            .args(&parts)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{parts:?}: {err}");
        assert!(err.contains(want), "{parts:?}: `{want}` not in {err}");
        assert!(!out.exists(), "a refused merge wrote {}", out.display());
    }
    let o = gasvdb()
        .args([
            "bake",
            "steam-teacup",
            "--shard",
            "1/2",
            "--frames",
            "1-2",
            "-o",
        ])
        .arg(dir.join("x.vdb"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}
