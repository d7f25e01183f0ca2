//! A seeded generator of gases no preset resembles, for the shadow tables' accuracy
//! (`tests/hostile_gases.rs`; a longer sweep in `benches/hostile_gases.rs`): thin dense
//! sheets at any orientation, small dense puffs, gases with holes (tori), anisotropic
//! boxes, dense cores in wispy halos, and lights that are hard on tables: suns grazing a
//! sheet or from below, lamps inside the gas, just outside its edge and far away (for a
//! core: inside it, beside it in the halo, and far), one to three at a time.
//!
//! Each case is a preset's TOML text, rendered by gasvdb as any preset file is.

#![allow(dead_code)]

use gasvdb::Drand48;

/// One generated gas: its name (kind and seed) and its preset.
pub struct HostileGas {
    /// What it is: `sheet-17`, `puff-3`…
    pub name: String,
    /// The preset, as a TOML file's text.
    pub toml: String,
}

/// A vector as TOML.
fn v3(v: [f32; 3]) -> String {
    format!("[{:.5}, {:.5}, {:.5}]", v[0], v[1], v[2])
}

fn normalize(v: [f32; 3]) -> [f32; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-9);
    [v[0] / l, v[1] / l, v[2] / l]
}

/// The unit normal of a shape rotated by `deg` (x, then y, then z) whose normal was +y.
fn rotated_y(deg: [f32; 3]) -> [f32; 3] {
    let [a, b, c] = deg.map(f32::to_radians);
    // R = Rz · Ry · Rx applied to (0, 1, 0).
    let (x, y, z) = (0.0f32, 1.0f32, 0.0f32);
    let (y, z) = (y * a.cos() - z * a.sin(), y * a.sin() + z * a.cos());
    let (x, z) = (x * b.cos() + z * b.sin(), -x * b.sin() + z * b.cos());
    let (x, y) = (x * c.cos() - y * c.sin(), x * c.sin() + y * c.cos());
    [x, y, z]
}

/// The `n`-th case of seed `seed`: the kind cycles through sheet, puff, holes, slab and
/// core, the rest is drawn from drand48 seeded by both.
pub fn case(seed: u64, n: u32) -> HostileGas {
    let mut r = Drand48::seeded(seed.wrapping_mul(7919).wrapping_add(u64::from(n)) as i64);
    let mut u = |lo: f32, hi: f32| lo + (hi - lo) * r.next_f64() as f32;
    let kinds = ["sheet", "puff", "holes", "slab", "core"];
    let kind = kinds[n as usize % kinds.len()];
    // An anisotropic box, its longest half extent 1.
    let half = [u(0.35, 1.0), u(0.35, 1.0), u(0.35, 1.0)];
    let m = half.iter().cloned().fold(0.0f32, f32::max);
    let half = half.map(|h| h / m);
    let resolution = 48 + (u(0.0, 1.0) * 17.0) as u32;
    let voxel = 2.0 / resolution as f32;
    let extinction = match kind {
        "sheet" | "puff" => u(15.0, 40.0),
        "core" => u(25.0, 60.0),
        _ => u(4.0, 15.0),
    };
    let mut exponent = 1.0f32;
    let mut shape = String::new();
    let mut sheet_normal = None;
    let mut centre = [0.0f32; 3];
    let mut radius = 1.0f32;
    match kind {
        "sheet" => {
            // About 5 voxels thick, at any orientation, within the box.
            let rot = [u(-80.0, 80.0), u(-180.0, 180.0), u(-80.0, 80.0)];
            let t = 2.5 * voxel * u(0.8, 1.3);
            let span = half.iter().cloned().fold(f32::INFINITY, f32::min) * 0.95;
            shape = format!(
                "[shape]\nkind = \"box\"\nhalf_extents = {}\nrotation_deg = {}\nfalloff = {:.5}\n",
                v3([span, t, span]),
                v3(rot),
                voxel
            );
            sheet_normal = Some(rotated_y(rot));
            radius = span;
        }
        "puff" => {
            // A small dense ball, 3 to 8 voxels across its radius, off centre.
            let rad = voxel * u(3.0, 8.0);
            centre = [0, 1, 2].map(|i| u(-0.4, 0.4) * half[i]);
            shape = format!(
                "[shape]\nkind = \"sphere\"\nradius = {rad:.5}\nposition = {}\nfalloff = {:.5}\n",
                v3(centre),
                voxel * 0.75
            );
            radius = rad;
        }
        "holes" => {
            let s = half.iter().cloned().fold(f32::INFINITY, f32::min);
            let major = s * u(0.45, 0.6);
            let minor = (s * u(0.12, 0.3)).min(s - major);
            let rot = [u(-90.0, 90.0), 0.0, u(-90.0, 90.0)];
            shape = format!(
                "[shape]\nkind = \"torus\"\nmajor_radius = {major:.5}\nminor_radius = {minor:.5}\nrotation_deg = {}\nfalloff = {:.5}\nturbulence = {:.5}\n",
                v3(rot),
                voxel,
                voxel * u(0.0, 2.0)
            );
            radius = major + minor;
        }
        "core" => {
            // A ball whose density eases in over its whole radius, raised to a power so
            // that its core is dense and its outer half a wispy halo; the turbulence moves
            // its edge by up to a third of the radius.
            let s = half.iter().cloned().fold(f32::INFINITY, f32::min);
            let rad = s * u(0.55, 0.9);
            centre = [0, 1, 2].map(|i| u(-0.1, 0.1) * half[i]);
            shape = format!(
                "[shape]\nkind = \"sphere\"\nradius = {rad:.5}\nposition = {}\nfalloff = {rad:.5}\nturbulence = {:.5}\n",
                v3(centre),
                rad * u(0.1, 0.33)
            );
            exponent = u(2.5, 4.0);
            radius = rad;
        }
        _ => {}
    }
    let mut lights = String::new();
    let count = 1 + (u(0.0, 1.0) * 3.0) as u32;
    for l in 0..count {
        let pick = u(0.0, 1.0);
        let name = format!("l{l}");
        if pick < 0.45 {
            // A sun: grazing the sheet, from below, or anywhere.
            let d = match sheet_normal {
                Some(nrm) if pick < 0.25 => {
                    // Within 4–15° of the sheet's plane, toward it.
                    let a = normalize([u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0)]);
                    let dot = a[0] * nrm[0] + a[1] * nrm[1] + a[2] * nrm[2];
                    let t = normalize([
                        a[0] - dot * nrm[0],
                        a[1] - dot * nrm[1],
                        a[2] - dot * nrm[2],
                    ]);
                    let e = u(4.0, 15.0).to_radians();
                    [
                        t[0] * e.cos() - nrm[0] * e.sin(),
                        t[1] * e.cos() - nrm[1] * e.sin(),
                        t[2] * e.cos() - nrm[2] * e.sin(),
                    ]
                }
                _ if pick < 0.3 => normalize([u(-0.5, 0.5), 1.0, u(-0.5, 0.5)]),
                _ => normalize([u(-1.0, 1.0), u(-1.0, 0.3), u(-1.0, 1.0)]),
            };
            lights += &format!(
                "[[light]]\nname = \"{name}\"\ntype = \"sun\"\ndirection = {}\nintensity = [3.0, 3.0, 3.0]\n\n",
                v3(d)
            );
        } else {
            // A lamp: inside, just outside the gas's edge, or far.
            let dir = normalize([u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0)]);
            let (dist, power) = if kind == "core" {
                // In the core, beside it in the halo, or far.
                if pick < 0.6 {
                    (radius * u(0.0, 0.15), 0.4)
                } else if pick < 0.8 {
                    (radius * u(0.3, 0.6), 0.5)
                } else {
                    (u(2.5, 4.0), 12.0)
                }
            } else if pick < 0.65 {
                (radius * u(0.0, 0.6), 0.4)
            } else if pick < 0.85 {
                (radius + voxel * u(1.0, 3.0), 0.6)
            } else {
                (u(2.5, 4.0), 12.0)
            };
            let p = [
                centre[0] + dir[0] * dist,
                centre[1] + dir[1] * dist,
                centre[2] + dir[2] * dist,
            ];
            lights += &format!(
                "[[light]]\nname = \"{name}\"\ntype = \"point\"\nposition = {}\nintensity = [{power}, {power}, {power}]\n\n",
                v3(p)
            );
        }
    }
    let eye = normalize([u(-1.0, 1.0), u(-0.6, 0.8), u(-1.0, 1.0)]);
    let toml = format!(
        "description = \"hostile gas {kind} (seed {seed}, case {n})\"\n\n\
         [model.basic_gas]\nmax_density = {:.4}\nexponent = {exponent:.3}\n\n\
         {shape}\n\
         [object]\nbounds_min = {}\nbounds_max = {}\nnoise_scale = [1.5, 1.5, 1.5]\nnoise_translation = [{:.3}, {:.3}, {:.3}]\n\n\
         [grid]\nresolution = {resolution}\n\n\
         {lights}\
         [camera]\nposition = {}\nlook_at = [0.0, 0.0, 0.0]\nfov_deg = 45.0\nwidth = 128\nheight = 96\n\n\
         [render]\nspp = 4\nextinction = {extinction:.3}\nalbedo = 1.0\nphase = [{{ weight = 0.8, g = 0.4 }}, {{ weight = 0.2, g = -0.3 }}]\nambient = [0.0, 0.0, 0.0]\n",
        u(0.6, 1.0),
        v3(half.map(|h| -h)),
        v3(half),
        u(0.0, 20.0),
        u(0.0, 20.0),
        u(0.0, 20.0),
        v3(eye.map(|e| e * 3.2)),
    );
    HostileGas {
        name: format!("{kind}-{n}"),
        toml,
    }
}

/// The `n`-th broad gas of seed `seed`, the case for coarse table cells: a soft ball or
/// box (its density easing in over most of its size, raised to a power up to 3) whose
/// turbulence stops at a pixel of 0.03 to 0.1 in noise space, baked at 160 to 224 voxels,
/// so that its paths are smooth at the voxel; lit by one to three of: a sun from anywhere,
/// a far lamp, a lamp just outside, and a lamp inside (whose 1/r² no coarse cell
/// follows).
pub fn broad(seed: u64, n: u32) -> HostileGas {
    let mut r = Drand48::seeded(seed.wrapping_mul(104_729).wrapping_add(u64::from(n)) as i64);
    let mut u = |lo: f32, hi: f32| lo + (hi - lo) * r.next_f64() as f32;
    let kind = ["ball", "box"][n as usize % 2];
    let half = [u(0.6, 1.0), u(0.6, 1.0), u(0.6, 1.0)];
    let m = half.iter().cloned().fold(0.0f32, f32::max);
    let half = half.map(|h| h / m);
    let s = half.iter().cloned().fold(f32::INFINITY, f32::min);
    let resolution = 160 + (u(0.0, 1.0) * 65.0) as u32;
    let size = s * u(0.7, 0.95);
    let shape = match kind {
        "ball" => format!(
            "[shape]\nkind = \"sphere\"\nradius = {size:.5}\nposition = [0.0, 0.0, 0.0]\nfalloff = {:.5}\nturbulence = {:.5}\n",
            size * u(0.6, 1.0),
            size * u(0.0, 0.25)
        ),
        _ => format!(
            "[shape]\nkind = \"box\"\nhalf_extents = {}\nrotation_deg = {}\nfalloff = {:.5}\nturbulence = {:.5}\n",
            v3([size, size * u(0.5, 1.0), size]),
            v3([u(-40.0, 40.0), u(-90.0, 90.0), 0.0]),
            size * u(0.4, 0.7),
            size * u(0.0, 0.2)
        ),
    };
    let mut lights = String::new();
    let count = 1 + (u(0.0, 1.0) * 3.0) as u32;
    for l in 0..count {
        let pick = u(0.0, 1.0);
        let dir = normalize([u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0)]);
        lights += &if pick < 0.4 {
            format!(
                "[[light]]\nname = \"l{l}\"\ntype = \"sun\"\ndirection = {}\nintensity = [3.0, 3.0, 3.0]\n\n",
                v3(dir)
            )
        } else {
            let (dist, power) = if pick < 0.7 {
                (u(2.5, 4.0), 12.0)
            } else if pick < 0.85 {
                (size * u(1.05, 1.3), 1.0)
            } else {
                (size * u(0.0, 0.5), 0.4)
            };
            format!(
                "[[light]]\nname = \"l{l}\"\ntype = \"point\"\nposition = {}\nintensity = [{power}, {power}, {power}]\n\n",
                v3(dir.map(|d| d * dist))
            )
        };
    }
    let eye = normalize([u(-1.0, 1.0), u(-0.6, 0.8), u(-1.0, 1.0)]);
    let toml = format!(
        "description = \"broad gas {kind} (seed {seed}, case {n})\"\n\n\
         [model.basic_gas]\nmax_density = {:.4}\nexponent = {:.3}\n\n\
         {shape}\n\
         [object]\nbounds_min = {}\nbounds_max = {}\nnoise_scale = [1.5, 1.5, 1.5]\nnoise_translation = [{:.3}, {:.3}, {:.3}]\npixel_size = {:.4}\n\n\
         [grid]\nresolution = {resolution}\n\n\
         {lights}\
         [camera]\nposition = {}\nlook_at = [0.0, 0.0, 0.0]\nfov_deg = 45.0\nwidth = 128\nheight = 96\n\n\
         [render]\nspp = 4\nextinction = {:.3}\nalbedo = 1.0\nphase = [{{ weight = 0.8, g = 0.4 }}, {{ weight = 0.2, g = -0.3 }}]\nambient = [0.0, 0.0, 0.0]\n",
        u(0.5, 1.0),
        u(1.0, 3.0),
        v3(half.map(|h| -h)),
        v3(half),
        u(0.0, 20.0),
        u(0.0, 20.0),
        u(0.0, 20.0),
        u(0.03, 0.1),
        v3(eye.map(|e| e * 3.2)),
        u(2.0, 12.0),
    );
    HostileGas {
        name: format!("broad-{kind}-{n}"),
        toml,
    }
}

/// The `n`-th gas of seed `seed` with a lamp inside dense gas, the case for equiangular
/// sampling: a dense turbulent ball (6 to 14 voxels across its radius, extinction 15 to
/// 40) with a lamp within its inner half, and half the time a sun too; seen from anywhere.
pub fn lamp_in_puff(seed: u64, n: u32) -> HostileGas {
    let mut r = Drand48::seeded(seed.wrapping_mul(104_729).wrapping_add(u64::from(n)) as i64);
    let mut u = |lo: f32, hi: f32| lo + (hi - lo) * r.next_f64() as f32;
    let resolution = 48 + (u(0.0, 1.0) * 17.0) as u32;
    let voxel = 2.0 / resolution as f32;
    let rad = voxel * u(6.0, 14.0);
    let centre = [u(-0.3, 0.3), u(-0.3, 0.3), u(-0.3, 0.3)];
    let dir = normalize([u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0)]);
    let dist = rad * u(0.0, 0.5);
    let lamp = [0, 1, 2].map(|i| centre[i] + dir[i] * dist);
    let mut lights = format!(
        "[[light]]\nname = \"lamp\"\ntype = \"point\"\nposition = {}\nintensity = [0.3, 0.3, 0.3]\n\n",
        v3(lamp)
    );
    if u(0.0, 1.0) < 0.5 {
        lights += &format!(
            "[[light]]\nname = \"sun\"\ntype = \"sun\"\ndirection = {}\nintensity = [2.0, 2.0, 2.0]\n\n",
            v3(normalize([u(-1.0, 1.0), u(-1.0, 0.3), u(-1.0, 1.0)]))
        );
    }
    let eye = normalize([u(-1.0, 1.0), u(-0.6, 0.8), u(-1.0, 1.0)]);
    let toml = format!(
        "description = \"a lamp in a dense puff (seed {seed}, case {n})\"\n\n\
         [model.basic_gas]\nmax_density = {:.4}\nexponent = 1.0\n\n\
         [shape]\nkind = \"sphere\"\nradius = {rad:.5}\nposition = {}\nfalloff = {:.5}\nturbulence = {:.5}\n\n\
         [object]\nbounds_min = [-1.0, -1.0, -1.0]\nbounds_max = [1.0, 1.0, 1.0]\nnoise_scale = [1.5, 1.5, 1.5]\nnoise_translation = [{:.3}, {:.3}, {:.3}]\n\n\
         [grid]\nresolution = {resolution}\n\n\
         {lights}\
         [camera]\nposition = {}\nlook_at = {}\nfov_deg = 40.0\nwidth = 96\nheight = 72\n\n\
         [render]\nspp = 4\nextinction = {:.3}\nalbedo = 1.0\nphase = [{{ weight = 1.0, g = 0.3 }}]\nambient = [0.0, 0.0, 0.0]\n",
        u(0.6, 1.0),
        v3(centre),
        voxel * 1.5,
        rad * u(0.0, 0.3),
        u(0.0, 20.0),
        u(0.0, 20.0),
        u(0.0, 20.0),
        v3([0, 1, 2].map(|i| centre[i] + eye[i] * rad * 5.0)),
        v3(centre),
        u(15.0, 40.0),
    );
    HostileGas {
        name: format!("lamp-in-puff-{n}"),
        toml,
    }
}
