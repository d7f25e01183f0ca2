//! vdb-rs 0.6, the independent Rust reader, against gasvdb's writer: every active voxel and
//! internal tile equal. (vdb-rs drops root tiles without a word — reference §16 — so root
//! tiles are left out of the comparison.)

mod common;

use std::fs::File;
use std::io::BufReader;

use common::*;
use gasvdb::vdb::{self, Codec, Metadata, Storage};
use glam::IVec3;
use vdb_rs::{VdbLevel, VdbReader};

fn vdb_rs_records(path: &std::path::Path, name: &str) -> Vec<Record> {
    let mut reader = VdbReader::new(BufReader::new(File::open(path).unwrap())).unwrap();
    let grid = reader
        .read_grid::<f32>(name)
        .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
    let mut out: Vec<Record> = grid
        .iter()
        .map(|(p, v, level)| {
            let o = IVec3::new(p.x as i32, p.y as i32, p.z as i32);
            let size = match level {
                VdbLevel::Voxel => 1,
                VdbLevel::Node3 => 8,
                VdbLevel::Node4 => 128,
            };
            (o, o + IVec3::splat(size - 1), v)
        })
        .collect();
    sort(&mut out);
    out
}

#[test]
fn vdb_rs_reads_gasvdb_files() {
    let dir = temp_dir("vdbrs");
    for codec in [Codec::Zip, Codec::Blosc, Codec::None] {
        for half in [false, true] {
            let storage = Storage { codec, half };
            let grids = [baked("smoke-column", 96, storage), feature_grid(storage)];
            let path = dir.join(format!("{codec:?}-{half}.vdb"));
            vdb::write_file(&path, &grids, &Metadata::new()).unwrap();
            let ours = vdb::read_file(&path).unwrap();
            for g in &grids {
                let mut want = records(&ours.grid(&g.name).unwrap().grid);
                want.retain(|(a, b, _)| (*b - *a).x < 4095);
                let got = vdb_rs_records(&path, &g.name);
                assert_same(
                    &format!("{} grid {}: gasvdb vs vdb-rs", path.display(), g.name),
                    &want,
                    &got,
                );
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
