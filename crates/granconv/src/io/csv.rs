//! CSV tables (pandas and polars read them as they are): the height
//! profiles and one row per averaging window. A `#` comment line first says
//! which run made them; read with `pd.read_csv(path, comment="#")`.

use crate::observe::fields::{ProfileRow, WindowRecord};
use crate::observe::species::SpeciesProfileRow;
use std::fmt::Write;

fn value(v: f64) -> String {
    if v.is_finite() { format!("{v}") } else { String::new() }
}

/// profiles.csv; a 3D run's (averaged over the depth) has the volume
/// fraction and T_z: `height,density,volume_fraction,T_x,T_y,T_z,T,ux,uy`.
pub fn profiles_csv(rows: &[ProfileRow], comment: &str) -> String {
    if rows.iter().any(|r| r.temperature_z.is_some()) {
        let mut s = format!("# {comment}\nheight,density,volume_fraction,T_x,T_y,T_z,T,ux,uy\n");
        for r in rows {
            let tz = r.temperature_z.unwrap_or(f64::NAN);
            let fields =
                [r.height, r.density, r.area_fraction, r.temperature_x, r.temperature_y, tz, r.temperature, r.ux, r.uy];
            let _ = writeln!(s, "{}", fields.map(value).join(","));
        }
        return s;
    }
    let mut s = format!("# {comment}\nheight,density,area_fraction,T_x,T_y,T,ux,uy\n");
    for r in rows {
        let fields =
            [r.height, r.density, r.area_fraction, r.temperature_x, r.temperature_y, r.temperature, r.ux, r.uy];
        let _ = writeln!(s, "{}", fields.map(value).join(","));
    }
    s
}

/// species-profiles.csv: one row per species and height (long format:
/// `df.pivot(index="height", columns="species", values="density")`).
pub fn species_profiles_csv(rows: &[SpeciesProfileRow], comment: &str) -> String {
    let mut s = format!("# {comment}\nspecies,height,density,area_fraction,T,T_rot\n");
    for r in rows {
        let fields = [r.height, r.density, r.area_fraction, r.temperature, r.rotational_temperature];
        let _ = writeln!(s, "{},{}", r.species, fields.map(value).join(","));
    }
    s
}

pub fn windows_csv(rows: &[WindowRecord], comment: &str) -> String {
    let mut s = format!(
        "# {comment}\nwindow,time,collisions_per_particle,delta,t_bottom,t_top,heat_flux_base,dissipation_rate,circulation,c_tot,c_tot_over_t,temperature,energy\n"
    );
    for w in rows {
        let fields = [
            w.time,
            w.collisions_per_particle,
            w.delta,
            w.t_bottom,
            w.t_top,
            w.heat_flux_base,
            w.dissipation_rate,
            w.circulation,
            w.c_tot,
            w.c_tot_over_t,
            w.temperature,
            w.energy,
        ];
        let _ = writeln!(s, "{},{}", w.index, fields.map(value).join(","));
    }
    s
}
