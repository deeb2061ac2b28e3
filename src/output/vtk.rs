//! VTK XML PolyData (.vtp) particle files, one per output time, with a .pvd collection that
//! ParaView opens as a time series. Data is raw binary in an appended section (little
//! endian, UInt64 block headers), which ParaView reads directly.

use super::write_atomic;
use crate::error::Result;
use crate::scene::{Scene, FLUID};
use std::path::Path;

/// The point arrays written, in order: (name, components).
pub const ARRAYS: [(&str, usize); 8] = [
    ("velocity", 3),
    ("pressure", 1),
    ("salinity", 1),
    ("density", 1),
    ("porosity", 1),
    ("kind", 1),
    ("id", 1),
    ("fluid_volume", 1),
];

/// Writes the fluid and inflow particles of a scene to `path` (.vtp).
pub fn write_vtp(path: &Path, scene: &Scene) -> Result<()> {
    let pt = &scene.particles;
    let idx: Vec<usize> = (0..pt.len())
        .filter(|&i| pt.kind[i] <= crate::scene::INFLOW)
        .collect();
    let n = idx.len();
    let mut blocks: Vec<Vec<f32>> = Vec::new();
    blocks.push(
        idx.iter()
            .flat_map(|&i| [pt.x[i] as f32, pt.y[i] as f32, 0.0])
            .collect(),
    );
    blocks.push(
        idx.iter()
            .flat_map(|&i| [pt.ux[i] as f32, pt.uy[i] as f32, 0.0])
            .collect(),
    );
    blocks.push(idx.iter().map(|&i| pt.p[i] as f32).collect());
    blocks.push(idx.iter().map(|&i| pt.c[i] as f32).collect());
    blocks.push(idx.iter().map(|&i| pt.rho[i] as f32).collect());
    blocks.push(idx.iter().map(|&i| pt.eps[i] as f32).collect());
    blocks.push(
        idx.iter()
            .map(|&i| if pt.kind[i] == FLUID { 0.0 } else { 1.0 })
            .collect(),
    );
    blocks.push(idx.iter().map(|&i| pt.id[i] as f32).collect());
    blocks.push(idx.iter().map(|&i| pt.vp[i] as f32).collect());
    // connectivity and offsets for one vertex per point
    let conn: Vec<i64> = (0..n as i64).collect();
    let offs: Vec<i64> = (1..=n as i64).collect();

    let mut xml = String::new();
    let mut offset = 0usize;
    xml.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    xml.push_str(&format!(
        "<PolyData>\n<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    ));
    xml.push_str(&format!(
        "<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray></FieldData>\n",
        scene.state.time
    ));
    xml.push_str("<PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    for (k, (name, comp)) in ARRAYS.iter().enumerate() {
        xml.push_str(&format!(
            "<DataArray type=\"Float32\" Name=\"{name}\" NumberOfComponents=\"{comp}\" format=\"appended\" offset=\"{offset}\"/>\n"
        ));
        offset += 8 + blocks[k + 1].len() * 4;
    }
    xml.push_str("</PointData>\n<Points>\n");
    xml.push_str(&format!(
        "<DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{offset}\"/>\n"
    ));
    offset += 8 + blocks[0].len() * 4;
    xml.push_str("</Points>\n<Verts>\n");
    xml.push_str(&format!(
        "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{offset}\"/>\n"
    ));
    offset += 8 + conn.len() * 8;
    xml.push_str(&format!(
        "<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{offset}\"/>\n"
    ));
    xml.push_str("</Verts>\n</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_");
    let mut bytes = xml.into_bytes();
    let put_f32 = |bytes: &mut Vec<u8>, v: &[f32]| {
        bytes.extend_from_slice(&((v.len() * 4) as u64).to_le_bytes());
        for x in v {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    };
    for b in &blocks[1..] {
        put_f32(&mut bytes, b);
    }
    put_f32(&mut bytes, &blocks[0]);
    for v in [&conn, &offs] {
        bytes.extend_from_slice(&((v.len() * 8) as u64).to_le_bytes());
        for x in v {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    bytes.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    write_atomic(path, &bytes)
}

/// Writes the .pvd collection listing (time, file name) pairs.
pub fn write_pvd(path: &Path, frames: &[(f64, String)]) -> Result<()> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n");
    for (t, f) in frames {
        s.push_str(&format!(
            "<DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
        ));
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}

/// A particle file read back (for tests): points and the named arrays.
#[derive(Debug, Default)]
pub struct VtpData {
    pub points: Vec<[f32; 3]>,
    pub arrays: Vec<(String, usize, Vec<f32>)>,
}

/// Reads a .vtp written by `write_vtp`.
pub fn read_vtp(path: &Path) -> std::io::Result<VtpData> {
    let bytes = std::fs::read(path)?;
    let bad = |m: &str| std::io::Error::new(std::io::ErrorKind::InvalidData, m.to_string());
    let marker = b"<AppendedData encoding=\"raw\">\n_";
    let pos = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .ok_or_else(|| bad("no appended data"))?;
    let head = String::from_utf8_lossy(&bytes[..pos]).to_string();
    let data = &bytes[pos + marker.len()..];
    let mut out = VtpData::default();
    for tag in head.split("<DataArray").skip(2) {
        let attr = |k: &str| -> Option<String> {
            let key = format!("{k}=\"");
            let s = tag.find(&key)? + key.len();
            let e = tag[s..].find('"')? + s;
            Some(tag[s..e].to_string())
        };
        let (Some(name), Some(ty), Some(off)) = (attr("Name"), attr("type"), attr("offset")) else {
            continue;
        };
        let off: usize = off.parse().map_err(|_| bad("offset"))?;
        let len = u64::from_le_bytes(data[off..off + 8].try_into().unwrap()) as usize;
        let body = &data[off + 8..off + 8 + len];
        if ty != "Float32" {
            continue;
        }
        let v: Vec<f32> = body
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let comp: usize = attr("NumberOfComponents")
            .and_then(|c| c.parse().ok())
            .unwrap_or(1);
        if name == "Points" {
            out.points = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        } else {
            out.arrays.push((name, comp, v));
        }
    }
    Ok(out)
}
