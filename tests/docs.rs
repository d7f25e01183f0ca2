//! The README and the pages of `docs/` as a newcomer meets them: the README short, with a
//! table of contents and no talk of issues or machines; every link resolving; every code
//! block fenced with its language; and the README's commands run as typed: the "Try it"
//! walkthrough and the main job, each in a folder of its own (`snippet_folder`), never
//! beside the user's own files. (The Blender and Python snippets of `docs/` run in
//! `tests/interop_blender.rs` and `tests/python.rs`.)

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{code_blocks, doc_pages, root};

/// The README, CONTRIBUTING and every page of `docs/`, with their texts.
fn pages() -> Vec<(PathBuf, String)> {
    let mut files = vec![root().join("README.md"), root().join("CONTRIBUTING.md")];
    files.extend(doc_pages());
    files
        .into_iter()
        .map(|f| {
            let t = std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            (f, t)
        })
        .collect()
}

#[test]
fn the_readme_is_short_and_for_a_newcomer() {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let lines = text.lines().count();
    assert!(lines <= 200, "the README has {lines} lines");
    assert!(text.contains("## Contents"), "no table of contents");
    for word in ["issue ", "Issue ", "this machine", "2-core"] {
        assert!(!text.contains(word), "the README speaks of `{word}`");
    }
}

/// Every relative link of every page names a file or folder of the repository.
#[test]
fn every_link_resolves() {
    let mut broken = Vec::new();
    for (file, text) in pages() {
        let dir = file.parent().unwrap();
        for part in text.split("](").skip(1) {
            let Some(end) = part.find(')') else { continue };
            let target = &part[..end];
            if target.starts_with("http") || target.starts_with('#') || target.is_empty() {
                continue;
            }
            let path = target.split('#').next().unwrap();
            if !dir.join(path).exists() {
                broken.push(format!("{}: {target}", file.display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// Every code block is fenced and says its language, so that it renders as code (an
/// indented block under a list item renders as a paragraph) and says where it runs.
#[test]
fn every_code_block_is_fenced_with_its_language() {
    let mut bad = Vec::new();
    for (file, text) in pages() {
        let mut fenced = 0;
        for (n, line) in text.lines().enumerate() {
            let t = line.trim_start();
            if let Some(lang) = t.strip_prefix("```") {
                fenced += 1;
                if fenced % 2 == 1 && lang.trim().is_empty() {
                    bad.push(format!(
                        "{}:{}: a fence without a language",
                        file.display(),
                        n + 1
                    ));
                }
            }
        }
        assert!(fenced % 2 == 0, "{}: a fence left open", file.display());
        let indented = code_blocks(&text).len() - fenced / 2;
        if indented > 0 {
            bad.push(format!(
                "{}: {indented} indented code block(s)",
                file.display()
            ));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The README's shell block that starts with `first`.
fn readme_shell(first: &str) -> String {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    code_blocks(&text)
        .into_iter()
        .find(|b| b.starts_with(first))
        .unwrap_or_else(|| panic!("no README block starting `{first}`"))
}

/// A folder of its own for running README snippets as typed, `target/snippets/NAME-PID/`:
/// cargo finds this repository's manifest from it as from the root, and its `target` links
/// to the build (the README's `$PWD/target/release`), so the snippet runs as a newcomer
/// types it while the user's own `try/` and `steam-teacup.vdb` beside the README are never
/// touched. Only this folder is removed afterwards.
fn snippet_folder(name: &str) -> PathBuf {
    let dir = root()
        .join("target/snippets")
        .join(format!("{name}-{}", std::process::id()));
    remove(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::os::unix::fs::symlink(root().join("target"), dir.join("target")).unwrap();
    dir
}

/// Runs `script` with bash in `dir`, cargo on PATH.
fn run_in(dir: &Path, script: &str) -> std::process::Output {
    let cargo = PathBuf::from(env!("CARGO"));
    let path = std::env::join_paths(
        std::iter::once(cargo.parent().unwrap().to_path_buf()).chain(std::env::split_paths(
            &std::env::var_os("PATH").unwrap_or_default(),
        )),
    )
    .unwrap();
    Command::new("bash")
        .args(["-euo", "pipefail", "-c", script])
        .current_dir(dir)
        .env("PATH", path)
        .output()
        .unwrap()
}

fn remove(p: &Path) {
    if p.is_symlink() || p.is_file() {
        std::fs::remove_file(p).unwrap();
    } else if p.is_dir() {
        std::fs::remove_dir_all(p).unwrap();
    }
}

/// Every file under `p` (a file or a folder) with its bytes, to tell that nothing changed.
fn snapshot(p: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    if p.is_file() {
        out.push((p.to_path_buf(), std::fs::read(p).unwrap()));
    } else if p.is_dir() {
        for e in std::fs::read_dir(p).unwrap().flatten() {
            out.extend(snapshot(&e.path()));
        }
    }
    out.sort();
    out
}

/// What the README tells a newcomer to make and keep, beside the README: the tests never
/// touch it.
fn users_files() -> Vec<(PathBuf, Vec<u8>)> {
    ["try", "steam-teacup.vdb", "steam-teacup.shadows.vdb"]
        .iter()
        .flat_map(|f| snapshot(&root().join(f)))
        .collect()
}

#[test]
fn the_readme_walkthrough_runs_as_typed() {
    let block = readme_shell("cargo build --release");
    let before = users_files();
    let dir = snippet_folder("walkthrough");
    let try_dir = dir.join("try");
    let o = run_in(&dir, &block);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(
        o.status.success(),
        "the walkthrough failed:\n{block}\n{out}\n{err}"
    );
    assert!(!err.contains("warning"), "the walkthrough warns: {err}");
    for f in ["steam.vdb", "steam.shadows.vdb", "steam.png"] {
        assert!(try_dir.join(f).is_file(), "no try/{f}");
    }
    assert!(
        out.contains("steam-teacup"),
        "presets lists no steam-teacup: {out}"
    );
    remove(&dir);
    assert!(
        before == users_files(),
        "the user's try/ or steam-teacup.vdb changed"
    );
}

#[test]
fn the_readme_main_job_runs_as_typed() {
    let block = readme_shell("cargo run --release -- bake");
    assert_eq!(block, "cargo run --release -- bake steam-teacup\n");
    assert!(readme_shell("bash .ci/run") == "bash .ci/run\n");
    let before = users_files();
    let dir = snippet_folder("main-job");
    let outputs = ["steam-teacup.vdb", "steam-teacup.shadows.vdb"].map(|f| dir.join(f));
    let o = run_in(&dir, &block);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    for p in &outputs {
        assert!(p.is_file(), "no {}", p.display());
    }
    // Read back as a user renders it: no warning (its tables pass their digests).
    let r = Command::new(env!("CARGO_BIN_EXE_gasvdb"))
        .args(["render", "steam-teacup.vdb", "-o", "main-job.exr"])
        .args(["--width", "32", "--height", "24", "--spp", "1", "-q"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let rerr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success() && !rerr.contains("warning"), "{rerr}");
    remove(&dir);
    assert!(
        before == users_files(),
        "the user's try/ or steam-teacup.vdb changed"
    );
}

/// Every embedded preset has its thumbnail in the Blender extension's preset lists
/// (`tools/blender/render_thumbnails.sh`), a PNG gasvdb rendered, and no thumbnail is of a
/// preset that is gone.
#[test]
fn every_preset_has_its_thumbnail() {
    let dir =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/blender/extension/gasvdb/thumbnails");
    let mut have: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    have.sort();
    let mut want: Vec<String> = gasvdb::preset::EMBEDDED
        .iter()
        .map(|(n, _)| format!("{n}.png"))
        .collect();
    want.sort();
    assert_eq!(have, want, "run tools/blender/render_thumbnails.sh");
    for n in &have {
        let bytes = std::fs::read(dir.join(n)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{n}");
        let (w, h) = (
            u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
            u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
        );
        assert_eq!((w, h), (128, 96), "{n}");
    }
}
