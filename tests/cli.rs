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

/// `--help` of every command (and of `export`'s targets) lists every option with words
/// of explanation after it: the commands are found from `gasvdb --help` itself, the
/// options from each command's usage.
#[test]
fn help_explains_every_option() {
    fn commands(prefix: &[String]) -> Vec<Vec<String>> {
        let mut args = prefix.to_vec();
        args.push("--help".into());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = gasvdb(&args);
        assert!(o.status.success(), "{args:?}");
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let mut found = vec![prefix.to_vec()];
        if let Some(list) = out.split("Commands:").nth(1) {
            for line in list.lines().skip(1).take_while(|l| !l.trim().is_empty()) {
                let name = line.split_whitespace().next().unwrap_or("");
                if !name.is_empty() && name != "help" {
                    let mut sub = prefix.to_vec();
                    sub.push(name.to_string());
                    found.extend(commands(&sub));
                }
            }
        }
        found
    }
    let all = commands(&[]);
    assert!(all.len() >= 10, "{all:?}");
    for cmd in &all {
        let mut args: Vec<&str> = cmd.iter().map(String::as_str).collect();
        args.push("--help");
        let out = String::from_utf8_lossy(&gasvdb(&args).stdout).into_owned();
        assert!(out.contains("Usage"), "{cmd:?}: {out}");
        let Some(options) = out.split("Options:").nth(1) else {
            continue;
        };
        let is_option = |l: &&str| {
            let indent = l.len() - l.trim_start().len();
            l.trim_start().starts_with('-') && indent <= 6
        };
        for line in options.lines().filter(is_option) {
            // `  -o, --output <FILE>  Where to write …`: a flag, then its words.
            let words = line
                .trim_start()
                .split_once("  ")
                .map_or("", |(_, w)| w.trim());
            let next_is_text = options
                .lines()
                .skip_while(|l| *l != line)
                .nth(1)
                .is_some_and(|n| n.starts_with("          ") && !n.trim().is_empty());
            assert!(
                words.len() > 3 || next_is_text,
                "{cmd:?}: the option `{}` has no explanation",
                line.trim()
            );
        }
    }
    let out = String::from_utf8_lossy(&gasvdb(&["sample", "--help"]).stdout).into_owned();
    assert!(out.contains("--at") && out.contains("--pixel-size") && out.contains("world point"));
}
