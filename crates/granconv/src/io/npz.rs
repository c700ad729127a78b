//! fields.npz: the averaged fields as numpy arrays, indexed [row, column]
//! (y first, so `plt.imshow(f["density"], origin="lower")` shows the box),
//! with the run's metadata as JSON in the uint8 array `metadata_json`
//! (`json.loads(bytes(f["metadata_json"]))`).

use crate::observe::fields::{Field, Measurements};
use ndarray::{Array1, Array2, Array3};
use ndarray_npy::NpzWriter;
use std::io::Cursor;

fn grid_array(field: &Field, values: &[f64]) -> Array2<f64> {
    Array2::from_shape_vec((field.grid.ny, field.grid.nx), values.to_vec()).expect("one value per cell")
}

fn windows_array(field: &Field, windows: &[Vec<f64>]) -> Array3<f64> {
    let flat: Vec<f64> = windows.iter().flatten().copied().collect();
    Array3::from_shape_vec((windows.len(), field.grid.ny, field.grid.nx), flat).expect("one value per cell and window")
}

/// The bytes of fields.npz.
/// `names`: the species' names (a mixture's; empty otherwise).
pub fn fields_npz(
    m: &Measurements,
    names: &[String],
    metadata_json: &str,
) -> Result<Vec<u8>, ndarray_npy::WriteNpzError> {
    let mut npz = NpzWriter::new(Cursor::new(Vec::new()));
    let f = &m.fields;
    let (x, y) = f.grid.centres();
    npz.add_array("x", &Array1::from(x))?;
    npz.add_array("y", &Array1::from(y))?;
    npz.add_array("density", &grid_array(f, &f.number_density))?;
    // the packing fraction: of the area (disks) or the volume (spheres)
    let packing = if f.temperature_z.is_empty() { "area_fraction" } else { "volume_fraction" };
    npz.add_array(packing, &grid_array(f, &f.area_fraction))?;
    npz.add_array("ux", &grid_array(f, &f.ux))?;
    npz.add_array("uy", &grid_array(f, &f.uy))?;
    let flux = |u: &[f64]| -> Vec<f64> { u.iter().zip(&f.mass_density).map(|(u, n)| u * n).collect() };
    npz.add_array("mass_flux_x", &grid_array(f, &flux(&f.ux)))?;
    npz.add_array("mass_flux_y", &grid_array(f, &flux(&f.uy)))?;
    npz.add_array("temperature", &grid_array(f, &f.temperature))?;
    npz.add_array("temperature_x", &grid_array(f, &f.temperature_x))?;
    npz.add_array("temperature_y", &grid_array(f, &f.temperature_y))?;
    if !f.temperature_z.is_empty() {
        // 3D: the depth's component
        npz.add_array("temperature_z", &grid_array(f, &f.temperature_z))?;
    }
    npz.add_array("window_time", &Array1::from(m.windows.iter().map(|w| w.time).collect::<Vec<f64>>()))?;
    npz.add_array("window_ux", &windows_array(f, &m.window_ux))?;
    npz.add_array("window_uy", &windows_array(f, &m.window_uy))?;
    npz.add_array("window_density", &windows_array(f, &m.window_density))?;
    let c = &m.circulation_field;
    let (cx, cy) = c.grid.centres();
    npz.add_array("circulation_x", &Array1::from(cx))?;
    npz.add_array("circulation_y", &Array1::from(cy))?;
    npz.add_array("circulation_ux", &grid_array(c, &c.ux))?;
    npz.add_array("circulation_uy", &grid_array(c, &c.uy))?;
    // the fine series of the roll travel speed (channel; empty in a box)
    npz.add_array("roll_time", &Array1::from(m.roll_times.clone()))?;
    npz.add_array("roll_mode_re", &Array1::from(m.roll_modes.iter().map(|m| m.0).collect::<Vec<f64>>()))?;
    npz.add_array("roll_mode_im", &Array1::from(m.roll_modes.iter().map(|m| m.1).collect::<Vec<f64>>()))?;
    // J(x) of each block of the fine series, [block, column]
    let columns = f.grid.nx;
    let flat: Vec<f64> = m.roll_flux.iter().flatten().copied().collect();
    npz.add_array(
        "roll_flux",
        &Array2::from_shape_vec((m.roll_flux.len(), columns), flat).expect("one value per column and block"),
    )?;
    if let Some(sp) = &m.species {
        // a mixture's fields: the mass density, the rotational temperature,
        // and per species (named as in summary.json's species, in order)
        npz.add_array("mass_density", &grid_array(f, &f.mass_density))?;
        npz.add_array("rotational_temperature", &grid_array(f, &sp.rotational_temperature))?;
        for (name, s) in names.iter().zip(&sp.fields) {
            npz.add_array(format!("density_{name}"), &grid_array(f, &s.number_density))?;
            npz.add_array(format!("area_fraction_{name}"), &grid_array(f, &s.area_fraction))?;
            npz.add_array(format!("temperature_{name}"), &grid_array(f, &s.temperature))?;
            npz.add_array(format!("rotational_temperature_{name}"), &grid_array(f, &s.rotational_temperature))?;
        }
    }
    if let Some(v) = &m.volume {
        // 3D: the fields on the 3D grid, indexed [z, y, x]
        let cube = |values: &[f64]| {
            Array3::from_shape_vec((v.nz, v.ny, v.nx), values.to_vec()).expect("one value per cell of the 3D grid")
        };
        let layers: Vec<f64> = (0..v.nz).map(|l| (l as f64 + 0.5) * v.spacing[2]).collect();
        npz.add_array("z_3d", &Array1::from(layers))?;
        npz.add_array("density_3d", &cube(&v.number_density))?;
        npz.add_array("ux_3d", &cube(&v.ux))?;
        npz.add_array("uy_3d", &cube(&v.uy))?;
        npz.add_array("uz_3d", &cube(&v.uz))?;
        npz.add_array("temperature_3d", &cube(&v.temperature))?;
    }
    npz.add_array("metadata_json", &Array1::from(metadata_json.as_bytes().to_vec()))?;
    Ok(npz.finish()?.into_inner())
}

/// What `granconv plot` needs back from fields.npz.
pub struct StoredFields {
    pub field: Field,
    pub window_ux: Vec<Vec<f64>>,
    pub window_uy: Vec<Vec<f64>>,
    pub window_density: Vec<Vec<f64>>,
    /// End time of each window.
    pub window_time: Vec<f64>,
    /// The fine roll series (channel): block end times and J(x) per block,
    /// `[block][column]`; empty in a box or in files written before it.
    pub roll_time: Vec<f64>,
    pub roll_flux: Vec<Vec<f64>>,
}

/// Reads fields.npz back (the box size comes from the run's summary).
pub fn read_fields(path: &std::path::Path, width: f64, height: f64) -> Result<StoredFields, String> {
    use crate::observe::grid::Grid;
    use ndarray_npy::NpzReader;
    let file = std::fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let mut npz = NpzReader::new(file).map_err(|e| format!("{} is not a readable npz file: {e}", path.display()))?;
    let mut grid2 = |name: &str| -> Result<Array2<f64>, String> {
        npz.by_name(name).map_err(|e| format!("{}: array `{name}`: {e}", path.display()))
    };
    let density = grid2("density")?;
    let (ny, nx) = density.dim();
    let grid = Grid { nx, ny, width, height };
    let flat = |a: Array2<f64>| a.iter().copied().collect::<Vec<f64>>();
    let area = grid.dx() * grid.dy();
    let number_density = flat(density);
    let field = Field {
        grid,
        mean_count: number_density.iter().map(|n| n * area).collect(),
        area_fraction: flat(grid2("area_fraction").or_else(|_| grid2("volume_fraction"))?),
        mass_density: match grid2("mass_density") {
            Ok(a) => flat(a),
            Err(_) => number_density.clone(),
        },
        ux: flat(grid2("ux")?),
        uy: flat(grid2("uy")?),
        temperature_x: flat(grid2("temperature_x")?),
        temperature_y: flat(grid2("temperature_y")?),
        temperature_z: grid2("temperature_z").map(flat).unwrap_or_default(),
        temperature: flat(grid2("temperature")?),
        number_density,
    };
    let mut windows = |name: &str| -> Result<Vec<Vec<f64>>, String> {
        let a: Array3<f64> = npz.by_name(name).map_err(|e| format!("{}: array `{name}`: {e}", path.display()))?;
        Ok(a.outer_iter().map(|w| w.iter().copied().collect()).collect())
    };
    let window_ux = windows("window_ux")?;
    let window_uy = windows("window_uy")?;
    let window_density = windows("window_density")?;
    let mut series = |name: &str| -> Vec<f64> {
        npz.by_name::<ndarray::OwnedRepr<f64>, ndarray::Ix1>(name).map(|a| a.to_vec()).unwrap_or_default()
    };
    let window_time = series("window_time");
    let roll_time = series("roll_time");
    let roll_flux: Vec<Vec<f64>> = npz
        .by_name::<ndarray::OwnedRepr<f64>, ndarray::Ix2>("roll_flux")
        .map(|a| a.outer_iter().map(|r| r.to_vec()).collect())
        .unwrap_or_default();
    Ok(StoredFields { window_ux, window_uy, window_density, window_time, roll_time, roll_flux, field })
}
