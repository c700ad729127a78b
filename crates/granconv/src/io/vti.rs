//! fields.vti: the averaged fields as VTK XML ImageData (ParaView), one
//! value per cell; x runs fastest, as in VTK. Empty cells (never visited)
//! hold 0 for the fields that are undefined there; `count` tells them apart.

use crate::observe::fields::Field;
use crate::observe::species::SpeciesMeasurements;
use crate::observe::volume::VolumeField;
use std::fmt::Write;

fn finite(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

/// `species`: a mixture's per-species fields with their names (a density,
/// area fraction, temperature and rotational temperature array each).
pub fn fields_vti(f: &Field, species: Option<(&[String], &SpeciesMeasurements)>, comment: &str) -> String {
    let (nx, ny) = (f.grid.nx, f.grid.ny);
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<!-- {} -->", comment.replace("--", "- -"));
    let _ = writeln!(s, "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\">");
    let _ = writeln!(
        s,
        "  <ImageData WholeExtent=\"0 {nx} 0 {ny} 0 0\" Origin=\"0 0 0\" Spacing=\"{} {} 1\">",
        f.grid.dx(),
        f.grid.dy()
    );
    let _ = writeln!(s, "    <Piece Extent=\"0 {nx} 0 {ny} 0 0\">");
    let _ = writeln!(s, "      <CellData Scalars=\"density\" Vectors=\"velocity\">");
    let scalar = |s: &mut String, name: &str, values: &[f64]| {
        let _ = write!(s, "        <DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">");
        for v in values {
            let _ = write!(s, " {}", finite(*v));
        }
        let _ = writeln!(s, " </DataArray>");
    };
    scalar(&mut s, "density", &f.number_density);
    scalar(&mut s, "area_fraction", &f.area_fraction);
    scalar(&mut s, "temperature", &f.temperature);
    scalar(&mut s, "temperature_x", &f.temperature_x);
    scalar(&mut s, "temperature_y", &f.temperature_y);
    scalar(&mut s, "count", &f.mean_count);
    if let Some((names, sp)) = species {
        scalar(&mut s, "mass_density", &f.mass_density);
        scalar(&mut s, "rotational_temperature", &sp.rotational_temperature);
        for (name, field) in names.iter().zip(&sp.fields) {
            scalar(&mut s, &format!("density_{name}"), &field.number_density);
            scalar(&mut s, &format!("area_fraction_{name}"), &field.area_fraction);
            scalar(&mut s, &format!("temperature_{name}"), &field.temperature);
            scalar(&mut s, &format!("rotational_temperature_{name}"), &field.rotational_temperature);
            scalar(&mut s, &format!("count_{name}"), &field.mean_count);
        }
    }
    let vector = |s: &mut String, name: &str, scale: &dyn Fn(usize) -> f64| {
        let _ =
            write!(s, "        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">");
        for c in 0..nx * ny {
            let _ = write!(s, " {} {} 0", finite(f.ux[c] * scale(c)), finite(f.uy[c] * scale(c)));
        }
        let _ = writeln!(s, " </DataArray>");
    };
    vector(&mut s, "velocity", &|_| 1.0);
    vector(&mut s, "mass_flux", &|c| f.mass_density[c]);
    let _ = writeln!(s, "      </CellData>");
    let _ = writeln!(s, "    </Piece>");
    let _ = writeln!(s, "  </ImageData>");
    let _ = writeln!(s, "</VTKFile>");
    s
}

/// A 3D run's fields.vti: the fields on the 3D grid (x fastest, then y,
/// then z), the image ParaView opens as a volume.
pub fn volume_vti(v: &VolumeField, comment: &str) -> String {
    let (nx, ny, nz) = (v.nx, v.ny, v.nz);
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<!-- {} -->", comment.replace("--", "- -"));
    let _ = writeln!(s, "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\">");
    let [dx, dy, dz] = v.spacing;
    let _ =
        writeln!(s, "  <ImageData WholeExtent=\"0 {nx} 0 {ny} 0 {nz}\" Origin=\"0 0 0\" Spacing=\"{dx} {dy} {dz}\">");
    let _ = writeln!(s, "    <Piece Extent=\"0 {nx} 0 {ny} 0 {nz}\">");
    let _ = writeln!(s, "      <CellData Scalars=\"density\" Vectors=\"velocity\">");
    for (name, values) in [("density", &v.number_density), ("temperature", &v.temperature), ("count", &v.mean_count)] {
        let _ = write!(s, "        <DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">");
        for x in values.iter() {
            let _ = write!(s, " {}", finite(*x));
        }
        let _ = writeln!(s, " </DataArray>");
    }
    let _ =
        write!(s, "        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">");
    for c in 0..v.ux.len() {
        let _ = write!(s, " {} {} {}", finite(v.ux[c]), finite(v.uy[c]), finite(v.uz[c]));
    }
    let _ = writeln!(s, " </DataArray>");
    let _ = writeln!(s, "      </CellData>");
    let _ = writeln!(s, "    </Piece>");
    let _ = writeln!(s, "  </ImageData>");
    let _ = writeln!(s, "</VTKFile>");
    s
}
