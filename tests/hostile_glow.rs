//! Seeded hostile cases of the glowing and coloured gas: mutations of the `[emission]`,
//! `[color]` and `[model.flame]` sections of every glowing preset (evil values, plausible
//! ones scaled by 0.05 to 20 or negated, typos, keys given twice) end in a bake whose every
//! grid is finite and in range and whose render is finite, or in exit 2 naming the key; and
//! bytes flipped in a glow grid's data (`flame`, `temperature`, `color`) are said (a
//! warning, or exit 2), never a silently different image, and never a panic.
//!
//! Commands run under a 1 GiB address-space limit (`prlimit`, where it exists) and a watchdog
//! of 60 s that only guards against hangs: these are not timings.

mod common;

use std::path::Path;
use std::process::Output;
use std::time::Duration;

use gasvdb::preset::EMBEDDED;
use gasvdb::vdb;
use gasvdb::{Drand48, MAX_TEMPERATURE, TEMPERATURE_SCALE};

const WATCHDOG: Duration = Duration::from_secs(60);
const MEMORY_LIMIT: u64 = 1 << 30;

/// Runs gasvdb with `args` in `dir`, limited in memory, killed by the watchdog.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    common::gasvdb_limited(dir, args, MEMORY_LIMIT, WATCHDOG)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Values that break things in place of a value: numbers, and other shapes and types.
const EVIL: [&str; 20] = [
    "-1.0",
    "0.0",
    "1e-30",
    "1e30",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "65536",
    "-0.0",
    "\"hot\"",
    "true",
    "[]",
    "[1.0, 2.0]",
    "[1.0, 2.0, 3.0, 4.0]",
    "[\"a\", \"b\", \"c\"]",
    "[nan, 0.5, 0.5]",
    "{ a = 1.0 }",
    "[[1.0, 2.0, 3.0]]",
];

/// The sections the mutations aim at.
const SECTIONS: [&str; 3] = ["[emission]", "[color]", "[model.flame]"];

fn pick<'a, T>(rng: &mut Drand48, items: &'a [T]) -> &'a T {
    &items[(rng.next_f64() * items.len() as f64) as usize % items.len()]
}

/// The indices of the `key = value` lines inside the aimed-at sections of `lines`.
fn aimed_lines(lines: &[String]) -> Vec<usize> {
    let mut inside = false;
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            inside = SECTIONS.contains(&t);
        } else if inside && t.contains('=') && !t.starts_with('#') {
            out.push(i);
        }
    }
    out
}

/// What a mutation did, for the message it must give when refused.
struct Mutation {
    text: String,
    /// The key a refusal must name (None: any message will do, as for a dropped line).
    key: Option<String>,
}

fn mutate(rng: &mut Drand48, source: &str) -> Mutation {
    let mut lines: Vec<String> = source.lines().map(str::to_string).collect();
    let aimed = aimed_lines(&lines);
    let i = *pick(rng, &aimed);
    let key = lines[i].split('=').next().unwrap().trim().to_string();
    let op = rng.next_f64();
    let key = if op < 0.35 {
        lines[i] = format!("{key} = {}", pick(rng, &EVIL));
        Some(key)
    } else if op < 0.6 {
        // A plausible value: every number of the line scaled by 0.05 to 20, or negated.
        let value = lines[i].split_once('=').map_or("", |(_, v)| v).to_string();
        let factor = if rng.next_f64() < 0.15 {
            -1.0
        } else {
            (0.05f64.ln() + rng.next_f64() * (20.0f64 / 0.05).ln()).exp()
        };
        let scaled: String = value
            .split_inclusive([',', '[', ']', ' '])
            .map(|part| {
                let t = part.trim_end_matches([',', '[', ']', ' ']);
                match t.parse::<f64>() {
                    Ok(x) => part.replacen(t, &format!("{:.4}", x * factor), 1),
                    Err(_) => part.to_string(),
                }
            })
            .collect();
        lines[i] = format!("{key} ={scaled}");
        Some(key)
    } else if op < 0.7 {
        lines.remove(i);
        None
    } else if op < 0.8 {
        let typo = format!("{key}_x");
        lines.insert(i + 1, format!("{typo} = 1.0"));
        Some(typo)
    } else if op < 0.9 {
        let copy = lines[i].clone();
        lines.insert(i + 1, copy);
        Some(key)
    } else {
        // Two values at once: the cross-checks (tip ≤ core, from < to) meet evil pairs.
        let j = *pick(rng, &aimed);
        let other = lines[j].split('=').next().unwrap().trim().to_string();
        lines[i] = format!("{key} = {}", pick(rng, &EVIL[..11]));
        lines[j] = format!("{other} = {}", pick(rng, &EVIL[..11]));
        None
    };
    Mutation {
        text: lines.join("\n") + "\n",
        key,
    }
}

/// Every value of every grid of `file`: finite, and in its grid's range.
fn grids_in_range(file: &Path, what: &str) -> Vec<String> {
    let f = vdb::read_file(file).unwrap_or_else(|e| panic!("{what}: {e}"));
    let mut names = Vec::new();
    for g in &f.grids {
        if let Some(grid) = &g.grid {
            let name = grid.name.clone();
            let max = match name.as_str() {
                "flame" => 1.0,
                "temperature" => MAX_TEMPERATURE / TEMPERATURE_SCALE,
                _ => f32::MAX,
            };
            grid.grid.tree.visit_leaves(&mut |leaf| {
                for v in leaf.values.iter() {
                    assert!(
                        v.is_finite() && *v >= 0.0 && *v <= max,
                        "{what}: {name} holds {v}"
                    );
                }
            });
            names.push(name);
        }
        if let Some(grid) = &g.vector {
            let name = grid.name.clone();
            grid.grid.tree.visit_leaves(&mut |leaf| {
                for v in leaf.values.iter() {
                    let ok = v.to_array().iter().all(|c| c.is_finite());
                    let in_range =
                        name != "color" || v.to_array().iter().all(|c| (0.0..=1.0).contains(c));
                    assert!(ok && in_range, "{what}: {name} holds {v}");
                }
            });
            names.push(name);
        }
    }
    names
}

/// The pixels of an EXR gasvdb wrote: every channel finite and not negative.
fn finite_image(path: &Path, what: &str) {
    use exr::prelude::*;
    let image = read_first_rgba_layer_from_file(
        path,
        |size, _| (size.width(), vec![[0f32; 4]; size.width() * size.height()]),
        |(w, px): &mut (usize, Vec<[f32; 4]>), pos, (r, g, b, a): (f32, f32, f32, f32)| {
            px[pos.y() * *w + pos.x()] = [r, g, b, a];
        },
    )
    .unwrap_or_else(|e| panic!("{what}: {e}"));
    for p in &image.layer_data.channel_data.pixels.1 {
        assert!(
            p.iter().all(|c| c.is_finite() && *c >= 0.0),
            "{what}: a pixel {p:?}"
        );
    }
}

#[test]
fn seeded_mutations_of_emission_and_color_end_in_a_result_or_an_error() {
    let dir = common::Scratch::new("hostile-glow", "mutations");
    let mut rng = Drand48::seeded(42);
    let glowing: Vec<&(&str, &str)> = EMBEDDED
        .iter()
        .filter(|(_, s)| s.contains("\n[emission]") || s.contains("\n[color]"))
        .collect();
    assert!(glowing.len() >= 3, "the glowing presets: {}", glowing.len());
    let (mut baked, mut refused) = (0, 0);
    for (name, source) in glowing {
        for case in 0..45 {
            let m = mutate(&mut rng, source);
            let what = format!("{name} case {case}:\n{}", m.text);
            std::fs::write(dir.join("p.toml"), &m.text).unwrap();
            let _ = std::fs::remove_file(dir.join("p.vdb"));
            let o = run_in(
                &dir,
                &[
                    "bake",
                    "p.toml",
                    "--resolution",
                    "32",
                    "--shadow-resolution",
                    "8",
                    "-o",
                    "p.vdb",
                    "-q",
                ],
            );
            let e = stderr(&o);
            assert!(!e.contains("panicked"), "{what}\n{e}");
            match o.status.code() {
                Some(2) => {
                    refused += 1;
                    assert!(e.starts_with("gasvdb: "), "{what}\n{e}");
                    if let Some(key) = &m.key {
                        assert!(e.contains(key.as_str()), "{what}\nnames no `{key}`: {e}");
                    }
                    assert!(!dir.join("p.vdb").exists(), "{what}: refused, yet wrote");
                }
                Some(0) => {
                    baked += 1;
                    let grids = grids_in_range(&dir.join("p.vdb"), &what);
                    assert!(grids.iter().any(|g| g == "density"), "{what}: {grids:?}");
                    let r = run_in(
                        &dir,
                        &[
                            "render", "p.vdb", "--width", "12", "--height", "9", "--spp", "1",
                            "-o", "p.exr", "-q",
                        ],
                    );
                    assert_eq!(r.status.code(), Some(0), "{what}\n{}", stderr(&r));
                    finite_image(&dir.join("p.exr"), &what);
                }
                other => panic!("{what}\nexit {other:?}: {e}"),
            }
        }
    }
    eprintln!("{baked} baked, {refused} refused");
    assert!(
        baked > 40 && refused > 40,
        "{baked} baked, {refused} refused"
    );
}

/// The byte range of grid `name`'s data (its tree: topology and values) in a `.vdb` file,
/// from its descriptor's offsets (the format's grid descriptor: name, type, parent, then
/// grid, block and end positions).
fn grid_data(bytes: &[u8], name: &str) -> std::ops::Range<usize> {
    let mut needle = (name.len() as u32).to_le_bytes().to_vec();
    needle.extend_from_slice(name.as_bytes());
    // The name as a descriptor's (followed by its type, `Tree_…`), not as a metadata value.
    let is_descriptor = |at: usize| {
        let p = at + needle.len();
        bytes.get(p + 4..p + 9) == Some(b"Tree_".as_slice())
    };
    let at = (0..bytes.len().saturating_sub(needle.len()))
        .find(|&at| bytes[at..].starts_with(&needle) && is_descriptor(at))
        .unwrap_or_else(|| panic!("no descriptor of {name}"));
    let mut p = at + needle.len();
    for _ in 0..2 {
        // The type and the instance parent.
        let n = u32::from_le_bytes(bytes[p..p + 4].try_into().unwrap()) as usize;
        p += 4 + n;
    }
    let pos = |k: usize| i64::from_le_bytes(bytes[p + 8 * k..p + 8 * k + 8].try_into().unwrap());
    let (block, end) = (pos(1) as usize, pos(2) as usize);
    assert!(block < end && end <= bytes.len(), "{name}: {block}..{end}");
    block..end
}

#[test]
fn seeded_flips_in_glow_grids_are_said_never_silent() {
    let dir = common::Scratch::new("hostile-glow", "flips");
    let mut rng = Drand48::seeded(43);
    let mut said = 0;
    for (preset, grids, codec) in [
        ("fire-column", ["flame", "temperature"], "none"),
        ("fire-column", ["flame", "temperature"], "zip"),
        ("coloured-fog", ["color", "color"], "blosc"),
    ] {
        let intact = format!("{preset}-{codec}.vdb");
        let o = run_in(
            &dir,
            &[
                "bake",
                preset,
                "--resolution",
                "40",
                "--compression",
                codec,
                "--shadows-in-file",
                "-o",
                &intact,
                "-q",
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let render_args = |file: &str, out: &str| {
            [
                "render", file, "--width", "24", "--height", "18", "--spp", "1", "-o", out,
            ]
            .map(str::to_string)
        };
        let args = render_args(&intact, "intact.png");
        let o = run_in(&dir, &args.each_ref().map(|s| s.as_str()));
        assert!(
            o.status.success() && !stderr(&o).contains("warning"),
            "{}",
            stderr(&o)
        );
        let intact_png = std::fs::read(dir.join("intact.png")).unwrap();
        let bytes = std::fs::read(dir.join(&intact)).unwrap();
        for case in 0..12 {
            let grid = *pick(&mut rng, &grids);
            let range = grid_data(&bytes, grid);
            let at = range.start + (rng.next_f64() * range.len() as f64) as usize;
            let bit = (rng.next_f64() * 8.0) as u32 % 8;
            let mut damaged = bytes.clone();
            damaged[at] ^= 1 << bit;
            std::fs::write(dir.join("d.vdb"), &damaged).unwrap();
            let what = format!("{intact}: {grid}'s byte {at}, bit {bit} (case {case})");
            let _ = std::fs::remove_file(dir.join("d.png"));
            let args = render_args("d.vdb", "d.png");
            let r = run_in(&dir, &args.each_ref().map(|s| s.as_str()));
            let e = stderr(&r);
            assert!(!e.contains("panicked"), "{what}: {e}");
            match r.status.code() {
                Some(2) => said += 1,
                Some(0) if e.contains("warning") => {
                    said += 1;
                    assert!(e.contains(grid), "{what}: the warning names no {grid}: {e}");
                }
                Some(0) => assert_eq!(
                    std::fs::read(dir.join("d.png")).unwrap(),
                    intact_png,
                    "{what}: a different image, and not a word"
                ),
                other => panic!("{what}: exit {other:?}: {e}"),
            }
            for args in [
                vec!["info", "d.vdb"],
                vec!["export", "nanovdb", "d.vdb", "-o", "d.nvdb", "-q"],
            ] {
                let o = run_in(&dir, &args);
                let e = stderr(&o);
                assert!(!e.contains("panicked"), "{what}: {args:?}: {e}");
                assert!(
                    matches!(o.status.code(), Some(0) | Some(2)),
                    "{what}: {args:?}: {:?} {e}",
                    o.status
                );
            }
        }
    }
    assert!(said >= 18, "{said} of 36 flips said");
}
