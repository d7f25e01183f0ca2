//! No output of any command may be one of its inputs, nor another of its outputs: a table
//! of every command that writes files × every output it writes × every way of naming an
//! input as that output (the same path, a `..` spelling, a symlink, a hard link) or two
//! outputs as one (a dangling symlink from one to the other). Each is refused with a
//! message (exit status 2) and leaves every input byte for byte as it was. The table is
//! checked against the commands `gasvdb --help` lists, so a command missing from it fails.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::temp_dir;

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

/// A closed box, a surface's mesh.
const BOX_OBJ: &str = "v -0.2 0 -0.2\nv 0.2 0 -0.2\nv 0.2 0 0.2\nv -0.2 0 0.2\n\
v -0.2 0.3 -0.2\nv 0.2 0.3 -0.2\nv 0.2 0.3 0.2\nv -0.2 0.3 0.2\n\
f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";

/// The fixture every case starts from: a preset file with a surface mesh beside it, a
/// bake of it with its sidecar, two frames of a sequence, two images and a bake's parts.
fn fixture(dir: &Path) {
    let base = gasvdb::preset::embedded("steam-teacup").expect("embedded");
    let toml = format!(
        "{base}\n[[surface]]\ntype = \"mesh\"\nmesh = \"mesh.obj\"\ncolor = [0.5, 0.5, 0.5]\n"
    );
    std::fs::write(dir.join("p.toml"), toml).unwrap();
    std::fs::write(dir.join("mesh.obj"), BOX_OBJ).unwrap();
    let run = |args: &[&str]| {
        let o = gasvdb().current_dir(dir).args(args).output().unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let small = ["--resolution", "16", "-q"];
    run(&[&["bake", "p.toml", "-o", "v.vdb"][..], &small].concat());
    run(&[
        &["bake", "p.toml", "--frames", "1-2", "-o", "f.####.vdb"][..],
        &small,
    ]
    .concat());
    for (k, name) in [("1/2", "part.1.vdb"), ("2/2", "part.2.vdb")] {
        run(&[&["bake", "p.toml", "--shard", k, "-o", name][..], &small].concat());
    }
    for name in ["a.exr", "b.exr"] {
        run(&[
            "render", "v.vdb", "-o", name, "--width", "16", "--height", "12", "-q",
        ]);
    }
}

/// One command of the table: its arguments with `OUT` for the output's name, the outputs
/// that gives (derived names included) and the inputs it reads.
struct Case {
    command: &'static str,
    args: &'static [&'static str],
    /// Each output's path, given `OUT` (relative to the case's folder).
    outputs: &'static [&'static str],
    inputs: &'static [&'static str],
}

const SMALL: &[&str] = &["--resolution", "16", "-q"];
const IMAGE: &[&str] = &["--width", "16", "--height", "12", "-q"];

fn cases() -> Vec<Case> {
    vec![
        Case {
            command: "bake",
            args: &["bake", "p.toml", "-o", "OUT.vdb"],
            outputs: &["OUT.vdb", "OUT.shadows.vdb"],
            inputs: &["p.toml", "mesh.obj"],
        },
        Case {
            command: "bake",
            args: &["bake", "p.toml", "--format", "nanovdb", "-o", "OUT.nvdb"],
            outputs: &["OUT.nvdb"],
            inputs: &["p.toml", "mesh.obj"],
        },
        Case {
            command: "bake",
            args: &["bake", "p.toml", "--frames", "1-2", "-o", "OUT.####.vdb"],
            outputs: &["OUT.0002.vdb", "OUT.0002.shadows.vdb"],
            inputs: &["p.toml", "mesh.obj"],
        },
        Case {
            command: "bake",
            args: &["bake", "p.toml", "--usd", "OUT.usda", "-o", "w.vdb"],
            outputs: &["OUT.usda"],
            inputs: &["p.toml", "mesh.obj"],
        },
        Case {
            command: "render",
            args: &["render", "v.vdb", "-o", "OUT.png"],
            outputs: &["OUT.png"],
            inputs: &["v.vdb", "v.shadows.vdb", "mesh.obj"],
        },
        Case {
            command: "render",
            args: &["render", "p.toml", "-o", "OUT.exr"],
            outputs: &["OUT.exr"],
            inputs: &["p.toml", "mesh.obj"],
        },
        Case {
            command: "render",
            args: &[
                "render",
                "f.####.vdb",
                "--frames",
                "1-2",
                "-o",
                "OUT.####.exr",
            ],
            outputs: &["OUT.0002.exr"],
            inputs: &["f.0002.vdb", "f.0002.shadows.vdb", "f.0001.vdb"],
        },
        Case {
            command: "export obj",
            args: &["export", "obj", "v.vdb", "-o", "OUT.obj"],
            outputs: &["OUT.obj", "OUT.mtl"],
            inputs: &["v.vdb", "mesh.obj"],
        },
        Case {
            command: "export obj",
            args: &["export", "obj", "p.toml", "-o", "OUT.obj"],
            outputs: &["OUT.obj", "OUT.mtl"],
            inputs: &["p.toml", "mesh.obj"],
        },
        Case {
            command: "export mitsuba",
            args: &["export", "mitsuba", "v.vdb", "--surfaces", "-o", "OUT"],
            outputs: &["OUT/scene.xml", "OUT/density.vol", "OUT/surface_8.obj"],
            inputs: &["v.vdb", "v.shadows.vdb", "mesh.obj"],
        },
        Case {
            command: "export mitsuba",
            args: &["export", "mitsuba", "p.toml", "-o", "OUT"],
            outputs: &["OUT/scene.xml", "OUT/density.vol"],
            inputs: &["p.toml", "mesh.obj"],
        },
        Case {
            command: "export usd",
            args: &["export", "usd", "v.vdb", "-o", "OUT.usda"],
            outputs: &["OUT.usda"],
            inputs: &["v.vdb", "v.shadows.vdb", "mesh.obj"],
        },
        Case {
            command: "export nanovdb",
            args: &["export", "nanovdb", "v.vdb", "-o", "OUT.nvdb"],
            outputs: &["OUT.nvdb"],
            inputs: &["v.vdb", "v.shadows.vdb"],
        },
        Case {
            command: "merge",
            args: &["merge", "part.1.vdb", "part.2.vdb", "-o", "OUT.vdb"],
            outputs: &["OUT.vdb", "OUT.shadows.vdb"],
            inputs: &["part.1.vdb", "part.2.vdb"],
        },
        Case {
            command: "compare",
            args: &["compare", "a.exr", "b.exr", "--diff", "OUT.png"],
            outputs: &["OUT.png"],
            inputs: &["a.exr", "b.exr"],
        },
    ]
}

/// Commands that write no file: left out of the table on purpose.
const WRITES_NOTHING: &[&str] = &["info", "presets", "sample", "schema", "help"];

/// The commands a `--help` lists.
fn commands(args: &[&str]) -> Vec<String> {
    let o = gasvdb().args(args).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    text.split("Commands:")
        .nth(1)
        .and_then(|t| t.split("\n\n").next())
        .unwrap_or("")
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

#[test]
fn the_table_covers_every_command_that_writes() {
    let table: Vec<&str> = cases().iter().map(|c| c.command).collect();
    let top = commands(&["--help"]);
    assert!(top.len() >= 8, "no commands in --help: {top:?}");
    for c in &top {
        if c == "export" {
            for e in commands(&["export", "--help"]) {
                let name = format!("export {e}");
                assert!(
                    e == "help" || table.contains(&name.as_str()),
                    "`{name}` writes files but is not in the table"
                );
            }
        } else {
            assert!(
                WRITES_NOTHING.contains(&c.as_str()) || table.contains(&c.as_str()),
                "`{c}` is neither in the table nor among the commands that write nothing"
            );
        }
    }
}

/// Every file under `dir` with its bytes (symlinks as their targets' text).
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let t = e.file_type().unwrap();
            if t.is_dir() {
                stack.push(p);
            } else if t.is_symlink() {
                let target = std::fs::read_link(&p).unwrap();
                out.push((p, target.into_os_string().into_encoded_bytes()));
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// The ways an output can name an input: how the output is made to be `input`, and the
/// text `OUT` becomes. `None` where the way does not apply to this output.
fn alias(dir: &Path, way: &str, output: &str, input: &str, main: bool) -> Option<String> {
    let out_path = |out: &str| dir.join(output.replace("OUT", out));
    match way {
        // The output's own name, given as the input's: only the main output's name is the
        // user's to give, and a frame pattern or a folder is left to the links.
        "same path" | "dotdot" => {
            if !main || output.contains('/') {
                return None;
            }
            if way == "dotdot" {
                std::fs::create_dir_all(dir.join("sub")).unwrap();
                Some(format!("=sub/../{input}"))
            } else {
                Some(format!("={input}"))
            }
        }
        "symlink" | "hard link" => {
            let p = out_path("o");
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            if way == "symlink" {
                std::os::unix::fs::symlink(dir.join(input), &p).unwrap();
            } else {
                std::fs::hard_link(dir.join(input), &p).unwrap();
            }
            Some("o".to_string())
        }
        _ => unreachable!(),
    }
}

#[test]
fn no_command_writes_over_an_input_or_another_output() {
    let dir = temp_dir("outputs-inputs");
    // Every case runs in the fixture itself (the `.vdb` files name its mesh by its
    // absolute path); what a case made is removed after it, and a damaged input is put
    // back from the pristine copy so that the next case starts as this one did.
    let d = dir.join("work");
    let pristine = dir.join("pristine");
    for f in [&d, &pristine] {
        std::fs::create_dir_all(f).unwrap();
    }
    fixture(&d);
    let original = snapshot(&d);
    for (p, _) in &original {
        std::fs::copy(p, pristine.join(p.strip_prefix(&d).unwrap())).unwrap();
    }
    let restore = || {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let keep = original.iter().any(|(q, _)| *q == p);
            let t = e.file_type().unwrap();
            if t.is_dir() {
                std::fs::remove_dir_all(&p).unwrap();
            } else if !keep || t.is_symlink() {
                std::fs::remove_file(&p).unwrap();
            }
        }
        for (p, bytes) in &original {
            if std::fs::read(p).ok().as_ref() != Some(bytes) {
                let _ = std::fs::remove_file(p);
                std::fs::copy(pristine.join(p.strip_prefix(&d).unwrap()), p).unwrap();
            }
        }
    };
    let mut tried = 0;
    let mut failures = Vec::new();
    let ways = ["same path", "dotdot", "symlink", "hard link"];
    for case in cases() {
        let extra: &[&str] = match case.command {
            "bake" => SMALL,
            "render" => IMAGE,
            "export mitsuba" => &["--resolution", "16"],
            _ => &[],
        };
        let mut attempts: Vec<(&str, &str, &str)> = Vec::new();
        for (i, output) in case.outputs.iter().enumerate() {
            for input in case.inputs {
                for way in ways {
                    attempts.push((way, output, input));
                }
            }
            // A dangling symlink from this output to the one before it.
            if i > 0 {
                attempts.push(("dangling", output, case.outputs[i - 1]));
            }
        }
        for (way, output, what) in attempts {
            restore();
            let main = output == case.outputs[0];
            let given = if way == "dangling" {
                // `what` is the other output: link this one to where that one goes.
                let this = d.join(output.replace("OUT", "o"));
                std::fs::create_dir_all(this.parent().unwrap()).unwrap();
                std::os::unix::fs::symlink(d.join(what.replace("OUT", "o")), &this).unwrap();
                Some("o".to_string())
            } else {
                alias(&d, way, output, what, main)
            };
            let Some(given) = given else { continue };
            // `=NAME` replaces the whole argument holding OUT, else NAME replaces OUT.
            let whole = given.strip_prefix('=');
            if whole.is_some()
                && case
                    .args
                    .iter()
                    .any(|a| a.contains("OUT") && a.contains('#'))
            {
                continue;
            }
            let args: Vec<String> = case
                .args
                .iter()
                .map(|a| match whole {
                    Some(w) if a.contains("OUT") => w.to_string(),
                    _ => a.replace("OUT", &given),
                })
                .chain(extra.iter().map(|s| s.to_string()))
                .collect();
            // A name of another kind (`-o p.toml` for an image) may be refused for its
            // kind first; any refusal that leaves the inputs alone is right there.
            let ext = |p: &str| Path::new(p).extension().map(|e| e.to_os_string());
            let same_kind = whole.is_none_or(|w| ext(w) == ext(output));
            let before = snapshot(&d);
            let o = gasvdb().current_dir(&d).args(&args).output().unwrap();
            tried += 1;
            let stderr = String::from_utf8_lossy(&o.stderr);
            let refused = o.status.code() == Some(2)
                && (!same_kind || stderr.contains("of this command") || stderr.contains("is both"));
            let after = snapshot(&d);
            if !refused || after != before {
                failures.push(format!(
                    "{} ({way}: {output} as {what}): rc {:?}, files {}: {}",
                    args.join(" "),
                    o.status.code(),
                    if after == before { "kept" } else { "CHANGED" },
                    stderr.trim()
                ));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!("{tried} aliasings refused");
    assert!(tried > 100, "only {tried} aliasings tried");
    assert!(
        failures.is_empty(),
        "{} of {tried} aliasings not refused or not harmless:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Output names that are not UTF-8 keep sidecars of their own (the sidecar's name is made
/// on the name's bytes).
#[test]
fn names_that_are_not_utf8_keep_their_own_sidecars() {
    use std::os::unix::ffi::OsStrExt;
    let dir = temp_dir("non-utf8-sidecars");
    for byte in [0xffu8, 0xfe] {
        let bytes = [b'g', byte, b'.', b'v', b'd', b'b'];
        let name = std::ffi::OsStr::from_bytes(&bytes);
        let o = gasvdb()
            .current_dir(&dir)
            .args(["bake", "steam-teacup", "--resolution", "16", "-q", "-o"])
            .arg(name)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let mut names: Vec<Vec<u8>> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().as_bytes().to_vec())
        .collect();
    names.sort();
    let side = |b: u8| {
        let mut n = vec![b'g', b];
        n.extend_from_slice(b".shadows.vdb");
        n
    };
    assert!(
        names.contains(&side(0xff)) && names.contains(&side(0xfe)),
        "each bake has its own sidecar: {:?}",
        names
            .iter()
            .map(|n| String::from_utf8_lossy(n).into_owned())
            .collect::<Vec<_>>()
    );
    assert_eq!(names.len(), 4, "two files and two sidecars");
    let _ = std::fs::remove_dir_all(&dir);
}
