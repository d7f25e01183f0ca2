//! The command-line tool as a user runs it: output, messages and exit statuses.

use std::process::{Command, Output};

fn gasvdb(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
        .args(args)
        .output()
        .expect("the gasvdb binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn presets_lists_every_chapter_figure() {
    let o = gasvdb(&["presets"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    for name in [
        "basic-gas-pow1",
        "basic-gas-pow2",
        "basic-gas-pow3",
        "basic-gas-sine",
        "patchy-fog",
        "steam-plain",
        "steam-spherical",
        "steam-teacup",
        "smoke-column",
    ] {
        let line = out
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("{name} missing"));
        assert!(line.len() > name.len() + 10, "{name} has no description");
    }
}

#[test]
fn sample_prints_density_at_points() {
    let o = gasvdb(&[
        "sample",
        "smoke-column",
        "--at",
        "-0.03,-0.8,0",
        "--at",
        "5,5,5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<Vec<f32>> = out
        .lines()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(&lines[0][..3], &[-0.03, -0.8, 0.0]);
    assert!(lines[0][3] > 0.0, "no smoke inside the column: {out}");
    assert_eq!(lines[1][3], 0.0);
}

#[test]
fn bad_presets_exit_2_with_file_line_and_key() {
    let dir = std::env::temp_dir().join(format!("gasvdb-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "[model.steam]\nexponent = -1.0\n[object]\nbounds_min = [0, 0, 0]\nbounds_max = [1, 1, 1]\n",
    )
    .unwrap();
    let p = path.to_str().unwrap();
    let o = gasvdb(&["sample", p, "--at", "0,0,0"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains(&format!("{p}:2:12")) && e.contains("model.steam.exponent"),
        "{e}"
    );

    let o = gasvdb(&["sample", "no-such-preset", "--at", "0,0,0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("steam-teacup"));

    let o = gasvdb(&["sample", "steam-teacup", "--at", "1,2"]);
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn help_explains_every_option() {
    for cmd in [
        &["--help"][..],
        &["sample", "--help"],
        &["presets", "--help"],
    ] {
        let o = gasvdb(cmd);
        assert!(o.status.success());
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("Usage"), "{out}");
    }
    let out = String::from_utf8_lossy(&gasvdb(&["sample", "--help"]).stdout).into_owned();
    assert!(out.contains("--at") && out.contains("--pixel-size") && out.contains("world point"));
}
