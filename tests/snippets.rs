//! Every shell, Python and Rust snippet of the README and of `docs/`, run as typed.
//!
//! `every_snippet_is_run_by_a_test` holds the list: each block of those pages is run here
//! (a page's shell blocks one after another in one shell, as a reader types them into one
//! terminal), by another test named in `RUNS` (which must exist), or is the test command
//! itself (`bash .ci/run`). A block added to a page and to no test fails it.
//!
//! The pages' blocks run in a folder of their own, `target/snippets/PAGE-PID/`, which links
//! `tools`, `presets` and `python` to this repository's and `target` to its build: what the
//! pages call "this repository's folder" for the commands, while nothing they write lands
//! beside the user's own files. Only that folder is removed afterwards, and the test fails
//! when the repository's folder gained an entry while the page ran.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{Tool, code_blocks, doc_pages, interop_main, root, root_entries};

/// Who runs a block.
enum Runner {
    /// This file: the page's test below.
    Here,
    /// Another test: its file and function.
    Test(&'static str, &'static str),
    /// `bash .ci/run`, the test command itself.
    TheTestCommand,
    /// Not a command: a preset fragment or a formula, with what checks it.
    NotACommand(&'static str),
}

/// Every block of the README and of docs/, by page and the start of its text.
const RUNS: &[(&str, &str, Runner)] = &[
    (
        "README.md",
        "cargo build --release",
        Runner::Test("tests/docs.rs", "the_readme_walkthrough_runs_as_typed"),
    ),
    (
        "README.md",
        "cargo run --release -- bake steam-teacup",
        Runner::Test("tests/docs.rs", "the_readme_main_job_runs_as_typed"),
    ),
    ("README.md", "bash .ci/run", Runner::TheTestCommand),
    ("animation.md", "mkdir -p try-motion", Runner::Here),
    ("architecture.md", "use gasvdb::prelude::*;", Runner::Here),
    (
        "benchmarks.md",
        "cargo bench --bench noise_and_models",
        Runner::Here,
    ),
    (
        "blender.md",
        "tools/blender/build_extension.sh",
        Runner::Test(
            "tests/interop_blender.rs",
            "the_install_runs_as_typed_in_a_fresh_home",
        ),
    ),
    (
        "blender.md",
        "import bpy, os\nbpy.ops.extensions.package_install_files",
        Runner::Test(
            "tests/interop_blender.rs",
            "the_install_runs_as_typed_in_a_fresh_home",
        ),
    ),
    (
        "blender.md",
        "import bpy, os\nbpy.ops.gasvdb.add_gas",
        Runner::Test(
            "tests/interop_blender.rs",
            "the_readme_blender_snippet_runs_as_typed",
        ),
    ),
    ("blender.md", "mkdir -p try-blender", Runner::Here),
    (
        "cluster.md",
        "tools/slurm/local_cluster.sh start",
        Runner::Here,
    ),
    ("command-line.md", "mkdir -p try-cli", Runner::Here),
    (
        "bounces.md",
        "cargo build --release && export PATH",
        Runner::Here,
    ),
    (
        "command-line.md",
        "cargo run --release -- render",
        Runner::Here,
    ),
    (
        "emission.md",
        "cargo build --release && export PATH",
        Runner::Here,
    ),
    (
        "emission.md",
        "description = \"A fire burning in a mug",
        Runner::Test("tests/glow.rs", "the_docs_fire_in_a_mug_runs_as_typed"),
    ),
    (
        "emission.md",
        "gasvdb bake fire-in-a-mug.toml",
        Runner::Test("tests/glow.rs", "the_docs_fire_in_a_mug_runs_as_typed"),
    ),
    (
        "emission.md",
        "E = σ",
        Runner::NotACommand("a formula: tests/glow.rs checks the emission against it"),
    ),
    (
        "flow.md",
        "cargo build --release && export PATH",
        Runner::Here,
    ),
    (
        "flow.md",
        "[flow]",
        Runner::Test("tests/snippets.rs", "flow_fragment"),
    ),
    (
        "flow.md",
        "gasvdb.bake(\"smoke-around-sphere\"",
        Runner::Test("tests/python.rs", "the_python_package_passes_its_tests"),
    ),
    ("nanovdb.md", "mkdir -p try-nanovdb", Runner::Here),
    (
        "python.md",
        "wheel=\"$(tools/python/build_wheel.sh)\"",
        Runner::Test(
            "tests/python.rs",
            "the_install_runs_as_typed_in_a_fresh_home",
        ),
    ),
    (
        "python.md",
        "import gasvdb",
        Runner::Test("tests/python.rs", "the_python_package_passes_its_tests"),
    ),
    (
        "shapes.md",
        "[shape]",
        Runner::NotACommand(
            "a commented fragment of a preset: tests/snippets.rs parses its keys with `gasvdb schema`",
        ),
    ),
    ("usd.md", "mkdir -p try-usd", Runner::Here),
];

/// A block of a page: the page's file name, the fence's language and the text.
struct Block {
    page: String,
    lang: String,
    text: String,
}

/// Every fenced block of the README and of docs/, in order.
fn blocks() -> Vec<Block> {
    let mut files = vec![root().join("README.md")];
    files.extend(doc_pages());
    let mut out = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let langs: Vec<String> = text
            .lines()
            .filter_map(|l| l.trim_start().strip_prefix("```"))
            .step_by(2)
            .map(|l| l.trim().to_string())
            .collect();
        for (lang, block) in langs.into_iter().zip(code_blocks(&text)) {
            out.push(Block {
                page: f.file_name().unwrap().to_string_lossy().into_owned(),
                lang,
                text: block,
            });
        }
    }
    out
}

/// The entry of `RUNS` for a block.
fn runner_of(b: &Block) -> Option<&'static (&'static str, &'static str, Runner)> {
    RUNS.iter()
        .find(|(page, start, _)| *page == b.page && b.text.starts_with(start))
}

/// The blocks of `page` that run here, in order.
fn page_blocks(page: &str) -> Vec<String> {
    let blocks: Vec<String> = blocks()
        .into_iter()
        .filter(|b| b.page == page && matches!(runner_of(b), Some((_, _, Runner::Here))))
        .map(|b| b.text)
        .collect();
    assert!(!blocks.is_empty(), "{page} has no block that runs here");
    blocks
}

fn every_snippet_is_run_by_a_test() {
    let mut problems = Vec::new();
    let all = blocks();
    for b in &all {
        if runner_of(b).is_none() {
            problems.push(format!(
                "{}: a ```{} block no test runs:\n{}",
                b.page, b.lang, b.text
            ));
        }
    }
    for (page, start, runner) in RUNS {
        if !all
            .iter()
            .any(|b| b.page == *page && b.text.starts_with(start))
        {
            problems.push(format!("{page}: no block starts `{start}` any more"));
        }
        if let Runner::Test(file, name) = runner {
            let text = std::fs::read_to_string(root().join(file)).unwrap_or_default();
            if !text.contains(&format!("fn {name}(")) {
                problems.push(format!(
                    "{page}: `{start}` names {file} {name}, which is not there"
                ));
            }
        }
        if let Runner::NotACommand(why) = runner {
            assert!(!why.is_empty());
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n\n"));
}

/// The page's folder, `target/snippets/PAGE-PID`, linking what the commands use of the
/// repository's folder.
fn page_folder(page: &str) -> PathBuf {
    let dir = root().join("target/snippets").join(format!(
        "{}-{}",
        page.trim_end_matches(".md"),
        std::process::id()
    ));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    for link in ["tools", "presets", "python", "target"] {
        std::os::unix::fs::symlink(root().join(link), dir.join(link)).unwrap();
    }
    dir
}

/// PATH with this cargo's folder first (the pages' `cargo run`), and the daemons' folders.
fn path_with_cargo() -> std::ffi::OsString {
    let cargo = PathBuf::from(env!("CARGO"));
    let mut dirs = vec![cargo.parent().unwrap().to_path_buf()];
    dirs.extend(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    ));
    for d in ["/usr/sbin", "/sbin"] {
        if !dirs.iter().any(|p| p == Path::new(d)) {
            dirs.push(d.into());
        }
    }
    std::env::join_paths(dirs).unwrap()
}

/// Runs the page's blocks in one bash, in the page's folder; returns the folder and the
/// output. Fails on a non-zero status, a panic, or an entry the run added to the
/// repository's folder.
fn run_page(page: &str) -> (PathBuf, String) {
    let script = page_blocks(page).join("\n");
    let dir = page_folder(page);
    let before = root_entries();
    let o = Command::new("bash")
        .args(["-euo", "pipefail", "-c", &script])
        .current_dir(&dir)
        .env("PATH", path_with_cargo())
        .env_remove("GASVDB")
        .output()
        .unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    assert!(
        o.status.success(),
        "{page}'s snippets failed ({}):\n{script}\n--- stdout\n{out}\n--- stderr\n{err}",
        o.status
    );
    assert!(!err.contains("panicked"), "{page}: {err}");
    let added: Vec<String> = root_entries().difference(&before).cloned().collect();
    assert!(
        added.is_empty(),
        "{page}'s snippets wrote into the repository's folder: {added:?}"
    );
    (dir, out + &err)
}

/// The files `dir` must hold after a page ran.
fn holds(page: &str, dir: &Path, files: &[&str]) {
    let missing: Vec<&&str> = files.iter().filter(|f| !dir.join(f).is_file()).collect();
    assert!(
        missing.is_empty(),
        "{page}: no {missing:?} in {}",
        dir.display()
    );
}

fn done(dir: PathBuf) {
    std::fs::remove_dir_all(dir).unwrap();
}

/// What a page's run must leave in its `try-…` folder, and what its output must say.
struct Expect {
    page: &'static str,
    folder: &'static str,
    files: &'static [&'static str],
    says: &'static [&'static str],
}

const ANIMATION: Expect = Expect {
    page: "animation.md",
    folder: "try-motion",
    files: &[
        "smoke/smoke.0001.vdb",
        "smoke/smoke.0024.vdb",
        "out/smoke.0024.png",
        "smoke.png",
        "out/steam.06.exr",
        "f12.exr",
    ],
    says: &[],
};

const COMMAND_LINE: Expect = Expect {
    page: "command-line.md",
    folder: "try-cli",
    files: &[
        "smoke.vdb",
        "patchy-fog.vdb",
        "steam.exr",
        "steam.png",
        "steam-teacup.vdb",
        "traced.png",
        "direct.png",
    ],
    says: &["steam-teacup"],
};

const BOUNCES: Expect = Expect {
    page: "bounces.md",
    folder: "try-bounces",
    files: &["single.png", "bounced.png", "mitsuba/scene.xml"],
    says: &[],
};

const EMISSION: Expect = Expect {
    page: "emission.md",
    folder: "try-fire",
    files: &[
        "fire.0001.vdb",
        "fire.0012.vdb",
        "fire.png",
        "smoke-only.png",
        "fog.vdb",
    ],
    says: &["temperature"],
};

const FLOW: Expect = Expect {
    page: "flow.md",
    folder: "try-flow",
    files: &["smoke.0001.vdb", "smoke.0012.vdb", "smoke.png"],
    says: &["vel"],
};

const NANOVDB: Expect = Expect {
    page: "nanovdb.md",
    folder: "try-nanovdb",
    files: &["tea.0002.nvdb", "smoke.0001.nvdb", "smoke.0006.nvdb"],
    says: &["density"],
};

const USD: Expect = Expect {
    page: "usd.md",
    folder: "try-usd",
    files: &["tea/scene.usda", "tea/tea.0012.vdb", "smoke.usda"],
    says: &[],
};

const BLENDER: Expect = Expect {
    page: "blender.md",
    folder: "try-blender",
    files: &[
        "cycles.exr",
        "mitsuba.exr",
        "diff.png",
        "crosscheck/gasvdb.png",
    ],
    says: &["PSNR"],
};

const CLUSTER: Expect = Expect {
    page: "cluster.md",
    folder: "try-cluster",
    files: &[
        "smoke/smoke-column.0001.vdb",
        "smoke/smoke-column.0024.vdb",
        "steam/steam-teacup.vdb",
    ],
    says: &[],
};

/// Runs `e`'s page and checks what it left and said; returns its `try-…` folder, then
/// removes the page's folder when `done` is called.
fn check(e: &Expect) -> (PathBuf, PathBuf) {
    let (dir, out) = run_page(e.page);
    let d = dir.join(e.folder);
    holds(e.page, &d, e.files);
    for word in e.says {
        assert!(
            out.contains(word),
            "{}: the output says no `{word}`:\n{out}",
            e.page
        );
    }
    (dir, d)
}

fn animation() {
    done(check(&ANIMATION).0);
}

fn command_line() {
    done(check(&COMMAND_LINE).0);
}

fn emission() {
    done(check(&EMISSION).0);
}

fn nanovdb() {
    done(check(&NANOVDB).0);
}

fn flow() {
    done(check(&FLOW).0);
}

fn bounces() {
    let (dir, folder) = check(&BOUNCES);
    let xml = std::fs::read_to_string(folder.join("mitsuba/scene.xml")).expect("the scene");
    assert!(xml.contains("name=\"max_depth\" value=\"6\""), "{xml}");
    done(dir);
}

/// The page's `[flow]` fragment is a valid `[flow]`: every key known, every value in range.
fn flow_fragment() {
    let block = blocks()
        .into_iter()
        .find(|b| b.page == "flow.md" && b.text.starts_with("[flow]"))
        .expect("the [flow] fragment");
    let doc: toml::Value = toml::from_str(&block.text).expect("TOML");
    let flow: gasvdb::FlowParams = doc["flow"].clone().try_into().expect("a [flow] section");
    flow.validate().expect("in range");
    assert!(
        !flow.octaves.is_empty() && !flow.obstacles.is_empty(),
        "{flow:?}"
    );
    // Its mesh obstacle names a mesh every preset finds.
    for o in &flow.obstacles {
        if let Some(m) = &o.mesh {
            assert!(
                gasvdb::preset::EMBEDDED_MESHES.iter().any(|(n, _)| n == m),
                "{m} is not an embedded mesh"
            );
        }
    }
}

fn usd() {
    done(check(&USD).0);
}

fn blender() {
    done(check(&BLENDER).0);
}

fn cluster() {
    let (dir, d) = check(&CLUSTER);
    // The daemons are gone: their pid files removed by `stop`.
    for name in ["munged", "slurmctld", "slurmd"] {
        assert!(
            !d.join(format!("slurm/{name}.pid")).exists(),
            "{name} was not stopped"
        );
    }
    done(dir);
}

/// benchmarks.md's block, as typed, at toy sizes (`GASVDB_BENCH_QUICK=1`, which every bench
/// and script honours): each prints its table, and none fails.
fn the_benchmarks_run_as_typed() {
    let script = page_blocks("benchmarks.md").join("\n");
    let dir = page_folder("benchmarks.md");
    let before = root_entries();
    let o = Command::new("bash")
        .args(["-euo", "pipefail", "-c", &script])
        .current_dir(&dir)
        .env("PATH", path_with_cargo())
        .env("GASVDB_BENCH_QUICK", "1")
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{script}\n{out}\n{err}");
    for line in [
        "noise/turbulence_0.01",
        "gasvdb-zip / openvdb-zip file size",
        "marches_s",
        "vdb_render -step 1 -shadowstep 3",
        "bake_fps",
        "== 4c. every preset at 512",
        "== 6. evaluated / active voxels",
        "== 7. shadow lookups traced instead",
        "fire-column: render with emission",
        "fog-knot: first preview",
    ] {
        assert!(
            out.contains(line),
            "no `{line}` in the benchmarks' output:\n{out}\n{err}"
        );
    }
    assert_eq!(
        before,
        root_entries(),
        "the benchmarks wrote beside the README"
    );
    done(dir);
}

/// architecture.md's Rust snippet: `library_snippet` below holds its lines, verbatim, and
/// runs in a child process of this binary in a folder of its own.
fn architecture() {
    let block = page_blocks("architecture.md").concat();
    let source = std::fs::read_to_string(root().join("tests/snippets.rs")).unwrap();
    let body: String = source
        .split("// architecture.md's snippet, verbatim:\n")
        .nth(1)
        .and_then(|s| s.split("    // (end of the snippet)").next())
        .unwrap()
        .lines()
        .map(|l| l.strip_prefix("    ").unwrap_or(l).to_string() + "\n")
        .collect();
    assert_eq!(
        body, block,
        "library_snippet is not architecture.md's snippet"
    );
    let dir = page_folder("architecture.md");
    let o = Command::new(std::env::current_exe().unwrap())
        .env("GASVDB_LIBRARY_SNIPPET_IN", &dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    holds("architecture.md", &dir, &["steam.vdb", "steam.shadows.vdb"]);
    done(dir);
}

/// The snippet of docs/architecture.md, run in the folder the parent names.
#[rustfmt::skip]
fn library_snippet() -> Result<gasvdb::Image, Box<dyn std::error::Error>> {
    // architecture.md's snippet, verbatim:
    use gasvdb::prelude::*;
    let steam = load_preset_with("steam-teacup", &[Override::new("grid.resolution", "96", "me")])?;
    let baked = bake_preset(&steam, &BakeOptions::default(), &())?;   // the command line's defaults
    baked.write("steam.vdb".as_ref(), &Default::default(), &())?;      // and its sidecar
    let image = RenderJob::from_input("steam.vdb", &RenderOptions::default())?.render(&());
    // (end of the snippet)
    Ok(image)
}

/// shapes.md's fragment names keys `gasvdb schema` knows, section by section.
fn shapes_fragment() {
    let block = blocks()
        .into_iter()
        .find(|b| b.page == "shapes.md" && b.text.starts_with("[shape]"))
        .unwrap()
        .text;
    let mut section = String::new();
    let mut checked = 0;
    for line in block.lines() {
        let line = line.split('#').next().unwrap().trim();
        if let Some(s) = line.strip_prefix('[') {
            section = s.trim_end_matches(']').to_string();
        } else if let Some((key, _)) = line.split_once('=') {
            let o = Command::new(env!("CARGO_BIN_EXE_gasvdb"))
                .args(["schema", &section])
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&o.stdout);
            let key = key.trim();
            assert!(
                o.status.success() && text.contains(key),
                "shapes.md: [{section}] {key} is not in `gasvdb schema {section}`:\n{text}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 9, "{checked} keys");
}

fn main() -> std::process::ExitCode {
    if let Some(dir) = std::env::var_os("GASVDB_LIBRARY_SNIPPET_IN") {
        std::env::set_current_dir(dir).unwrap();
        return match library_snippet() {
            Ok(image) if image.width > 0 => std::process::ExitCode::SUCCESS,
            Ok(_) => std::process::ExitCode::FAILURE,
            Err(e) => {
                eprintln!("{e}");
                std::process::ExitCode::FAILURE
            }
        };
    }
    interop_main(&[
        (
            "every_snippet_is_run_by_a_test",
            &[],
            every_snippet_is_run_by_a_test,
        ),
        ("the_architecture_snippet_runs_as_typed", &[], architecture),
        (
            "the_benchmarks_run_as_typed",
            &[Tool::PyOpenVdb, Tool::VdbPrint, Tool::VdbToolCommand],
            the_benchmarks_run_as_typed,
        ),
        ("the_shapes_fragment_names_known_keys", &[], shapes_fragment),
        (
            "the_animation_snippets_run_as_typed",
            &[Tool::Bpy],
            animation,
        ),
        ("the_command_line_snippets_run_as_typed", &[], command_line),
        ("the_emission_snippets_run_as_typed", &[], emission),
        ("the_flow_snippets_run_as_typed", &[], flow),
        ("the_bounces_snippets_run_as_typed", &[], bounces),
        ("the_flow_fragment_is_a_valid_flow", &[], flow_fragment),
        ("the_nanovdb_snippets_run_as_typed", &[], nanovdb),
        ("the_usd_snippets_run_as_typed", &[], usd),
        (
            "the_blender_snippets_run_as_typed",
            &[Tool::Bpy, Tool::Mitsuba],
            blender,
        ),
        ("the_cluster_snippets_run_as_typed", &[Tool::Slurm], cluster),
    ])
}
