//! Tabulated density profile (issue 32): `atmosphere.model = "table"`, a CSV of altitude [m],
//! density [kg/m³] and optionally temperature [K], interpolated log-linearly.
//!
//! Between nodes `h_i ≤ z < h_{i+1}` the density is the exponential through both,
//! `ρ(z) = s·ρ_i·exp(κ_i (z − h_i))` with `κ_i = ln(ρ_{i+1}/ρ_i)/(h_{i+1} − h_i)` (the local
//! inverse scale height, negative where density falls), exact at the nodes (`exp(0) = 1`) and
//! exact for an exponential profile up to rounding. Below the first node and above the last the
//! end segment's exponential is continued (above: up to `limit_altitude_m`, where the density
//! becomes zero). `z = h − Δh` with `Δh` the profile's upward shift (`altitude_shift_m`, the
//! dust-storm case) and `s` the density scale. The bracket of `z` is found in O(1) from a
//! uniform grid of cells over the table (each cell lists the nodes inside it; a binary search
//! runs over those few), so a table costs about what the exponential does.
//!
//! Caveat: log-linear interpolation is exact for an isothermal layer between nodes; a table
//! coarser than the local scale height under-resolves the curvature of ln ρ (the ready profile
//! is tabulated every 1 km, against scale heights of 6–11 km).

use std::path::Path;

use crate::error::SpecError;

/// Largest profile file accepted [bytes]: 4 MiB, far above a 1 m grid over 300 km of text.
pub(crate) const MAX_PROFILE_BYTES: u64 = 4 << 20;

/// Most rows a profile may have.
pub(crate) const MAX_PROFILE_ROWS: usize = 100_000;

/// Most cells of the uniform bracket grid.
const MAX_CELLS: usize = 1 << 16;

/// One parsed row of a profile file: altitude [m], density [kg/m³], temperature [K].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Altitude above the ellipsoid [m].
    pub altitude: f64,
    /// Density [kg/m³].
    pub density: f64,
    /// Temperature [K], when the file has a third column.
    pub temperature: Option<f64>,
}

/// A profile's rows as read from a file (validated: ≥ 2 rows, altitudes finite and strictly
/// increasing, densities finite and > 0, temperatures finite and > 0 in every row or none).
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileData {
    /// The rows, by increasing altitude.
    pub rows: Vec<Row>,
}

/// The error for a bad profile: the key `atmosphere.profile`, the value as written (cut to 40
/// characters) and what is allowed, followed by the file and line.
fn bad(path: &Path, line: usize, value: &str, allowed: impl Into<String>) -> SpecError {
    let shown: String = value.chars().take(40).collect();
    SpecError::new(
        "atmosphere.profile",
        format!("{shown:?}"),
        format!(
            "{}; in profile {}, line {line}",
            allowed.into(),
            path.display()
        ),
    )
}

/// One number of a row, or the error naming the file, line and field.
fn field(path: &Path, line: usize, text: &str, what: &str) -> Result<f64, SpecError> {
    let t = text.trim();
    let v: f64 = t.parse().map_err(|_| {
        bad(
            path,
            line,
            t,
            format!(
                "a number for the {what} (CSV: altitude_m, density_kg_per_m3[, temperature_k])"
            ),
        )
    })?;
    if !v.is_finite() {
        return Err(bad(path, line, t, format!("a finite {what}")));
    }
    Ok(v)
}

impl ProfileData {
    /// Reads and validates a profile file: a regular file of at most [`MAX_PROFILE_BYTES`]
    /// (the bounded reader of [`crate::input`]), UTF-8, at most [`MAX_PROFILE_ROWS`] data rows.
    /// Empty lines and lines starting with `#` are skipped; one header line (a first non-comment
    /// line whose first field is not a number, e.g. `altitude_m,density_kg_per_m3`) is allowed.
    pub fn read(path: &Path) -> Result<ProfileData, SpecError> {
        let text = crate::input::read_text_limited(path, "atmosphere profile", MAX_PROFILE_BYTES)
            .map_err(|e| {
            SpecError::new(
                "atmosphere.profile",
                format!("{:?}", path.display().to_string()),
                format!("a readable CSV profile file ({})", e.allowed),
            )
        })?;
        Self::parse(&text, path)
    }

    /// Parses and validates the text of a profile file (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<ProfileData, SpecError> {
        let mut rows: Vec<Row> = Vec::new();
        let mut header_allowed = true;
        let mut last_line = 0;
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            last_line = line;
            let l = raw.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            let parts: Vec<&str> = l.split(',').collect();
            if header_allowed && parts[0].trim().parse::<f64>().is_err() {
                header_allowed = false;
                continue;
            }
            header_allowed = false;
            if !(2..=3).contains(&parts.len()) {
                return Err(bad(
                    path,
                    line,
                    l,
                    "2 or 3 comma-separated numbers: altitude_m, density_kg_per_m3[, temperature_k]",
                ));
            }
            if rows.len() == MAX_PROFILE_ROWS {
                return Err(bad(
                    path,
                    line,
                    l,
                    format!("at most {MAX_PROFILE_ROWS} rows"),
                ));
            }
            let altitude = field(path, line, parts[0], "altitude [m]")?;
            let density = field(path, line, parts[1], "density [kg/m^3]")?;
            let temperature = match parts.get(2) {
                Some(t) => Some(field(path, line, t, "temperature [K]")?),
                None => None,
            };
            if density <= 0.0 {
                return Err(bad(path, line, parts[1].trim(), "a density > 0 [kg/m^3]"));
            }
            if let Some(t) = temperature
                && t <= 0.0
            {
                return Err(bad(path, line, parts[2].trim(), "a temperature > 0 [K]"));
            }
            if let Some(prev) = rows.last() {
                if altitude <= prev.altitude {
                    return Err(bad(
                        path,
                        line,
                        parts[0].trim(),
                        format!(
                            "altitudes strictly increasing (the row before is at {} m)",
                            prev.altitude
                        ),
                    ));
                }
                if prev.temperature.is_some() != temperature.is_some() {
                    return Err(bad(
                        path,
                        line,
                        l,
                        "the same number of columns in every row (a temperature in all or none)",
                    ));
                }
            }
            rows.push(Row {
                altitude,
                density,
                temperature,
            });
        }
        if rows.len() < 2 {
            return Err(bad(
                path,
                last_line,
                &format!("{} data rows", rows.len()),
                "at least 2 rows of altitude_m, density_kg_per_m3[, temperature_k]",
            ));
        }
        let span = rows[rows.len() - 1].altitude - rows[0].altitude;
        if !span.is_finite() {
            return Err(bad(
                path,
                last_line,
                &format!(
                    "altitudes {} to {} m",
                    rows[0].altitude,
                    rows[rows.len() - 1].altitude
                ),
                "a finite altitude span",
            ));
        }
        Ok(ProfileData { rows })
    }
}

/// A tabulated density profile, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Table {
    /// Node altitudes `h_i` [m].
    altitude: Vec<f64>,
    /// `s·ρ_i` [kg/m³].
    density: Vec<f64>,
    /// `κ_i` of segment i (n − 1 of them) [1/m].
    slope: Vec<f64>,
    /// Temperatures at the nodes [K], if the file has them.
    temperature: Option<Vec<f64>>,
    /// Profile shift Δh [m]: the density at h is the table's at h − Δh.
    shift: f64,
    /// Bracket grid: cell c covers `[h_0 + c·w, h_0 + (c+1)·w)`, `1/w`.
    inv_cell: f64,
    /// `start[c]`: the number of inner nodes (1..n−1) whose cell is below c (cells + 1 entries).
    start: Vec<u32>,
}

impl Table {
    /// Multiplies every density by `factor` (the log-linear interpolation of the scaled nodes
    /// is the scaled interpolation; the slopes are unchanged).
    pub(crate) fn scale(&mut self, factor: f64) {
        for d in &mut self.density {
            *d *= factor;
        }
    }

    /// The profile of `data` scaled by `density_scale` and shifted up by `shift` [m].
    pub fn new(data: &ProfileData, density_scale: f64, shift: f64) -> Table {
        let altitude: Vec<f64> = data.rows.iter().map(|r| r.altitude).collect();
        let density: Vec<f64> = data
            .rows
            .iter()
            .map(|r| density_scale * r.density)
            .collect();
        let slope = data
            .rows
            .windows(2)
            .map(|w| (w[1].density / w[0].density).ln() / (w[1].altitude - w[0].altitude))
            .collect();
        let temperature = data
            .rows
            .iter()
            .map(|r| r.temperature)
            .collect::<Option<Vec<f64>>>();
        let n = altitude.len();
        let cells = (2 * (n - 1)).clamp(1, MAX_CELLS);
        let span = altitude[n - 1] - altitude[0];
        let mut t = Table {
            altitude,
            density,
            slope,
            temperature,
            shift,
            inv_cell: cells as f64 / span,
            start: Vec::new(),
        };
        // The same cell function as the lookup's, so that a node and a query agree on cells.
        let mut start = vec![0u32; cells + 1];
        for k in 1..n - 1 {
            start[t.cell(t.altitude[k]) + 1] += 1;
        }
        for c in 0..cells {
            start[c + 1] += start[c];
        }
        t.start = start;
        t
    }

    /// The cell of altitude `z` (clamped to the grid).
    #[inline]
    fn cell(&self, z: f64) -> usize {
        let c = ((z - self.altitude[0]) * self.inv_cell).max(0.0) as usize;
        c.min(self.start.len() - 2)
    }

    /// The segment i with `h_i ≤ z < h_{i+1}` (0 below the table, n − 2 above it).
    #[inline]
    fn segment(&self, z: f64) -> usize {
        let n = self.altitude.len();
        if n == 2 || z < self.altitude[1] {
            return 0;
        }
        if z >= self.altitude[n - 2] {
            return n - 2;
        }
        let c = self.cell(z);
        let (lo, hi) = (self.start[c] as usize, self.start[c + 1] as usize);
        // Inner nodes lo+1..=hi share the cell of z: count those at or below it.
        lo + self.altitude[lo + 1..=hi].partition_point(|&h| h <= z)
    }

    /// Density at altitude `h` [kg/m³] (log-linear between nodes, the end segments'
    /// exponentials beyond them). No limit here: [`super::Atmosphere`] applies it.
    #[inline]
    pub fn density(&self, h: f64) -> f64 {
        let z = h - self.shift;
        let n = self.altitude.len();
        if z >= self.altitude[n - 1] {
            // Above the table: the last segment's exponential from the last node (exact there).
            return self.density[n - 1] * (self.slope[n - 2] * (z - self.altitude[n - 1])).exp();
        }
        let i = self.segment(z);
        self.density[i] * (self.slope[i] * (z - self.altitude[i])).exp()
    }

    /// `−d ln ρ/dh` at altitude `h` [1/m]: the local inverse scale height.
    #[inline]
    pub(crate) fn inv_scale_height(&self, h: f64) -> f64 {
        -self.slope[self.segment(h - self.shift)]
    }

    /// Temperature at altitude `h` [K], linear between nodes and held at the end values
    /// beyond them; `None` when the file has no temperature column. Read for the heating
    /// model; drag does not use it.
    pub fn temperature(&self, h: f64) -> Option<f64> {
        let t = self.temperature.as_ref()?;
        let z = h - self.shift;
        let n = self.altitude.len();
        if z <= self.altitude[0] {
            return Some(t[0]);
        }
        if z >= self.altitude[n - 1] {
            return Some(t[n - 1]);
        }
        let i = self.segment(z);
        let f = (z - self.altitude[i]) / (self.altitude[i + 1] - self.altitude[i]);
        Some(t[i] + f * (t[i + 1] - t[i]))
    }

    /// The node altitudes [m].
    pub fn altitudes(&self) -> &[f64] {
        &self.altitude
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(rows: &[(f64, f64)]) -> ProfileData {
        ProfileData {
            rows: rows
                .iter()
                .map(|&(altitude, density)| Row {
                    altitude,
                    density,
                    temperature: None,
                })
                .collect(),
        }
    }

    /// The table is exact at its nodes (bit for bit: `exp(0) = 1`), for uneven spacing.
    #[test]
    fn exact_at_the_nodes() {
        let rows: Vec<(f64, f64)> = (0..50)
            .map(|i| {
                let h = 1000.0 * (i as f64) + 37.0 * ((i * i) % 7) as f64;
                (
                    h,
                    1e-2 * (-(h / 7000.0)).exp() * (1.0 + 0.1 * ((i % 3) as f64)),
                )
            })
            .collect();
        let t = Table::new(&data(&rows), 1.0, 0.0);
        for &(h, rho) in &rows {
            assert_eq!(t.density(h), rho, "at {h} m");
        }
        let scaled = Table::new(&data(&rows), 2.5, 0.0);
        for &(h, rho) in &rows {
            assert_eq!(scaled.density(h), 2.5 * rho, "scaled at {h} m");
        }
    }

    /// Sampled from an exponential, the table reproduces it between and beyond the nodes to
    /// rounding (log-linear interpolation is exact for an exponential).
    #[test]
    fn reproduces_an_exponential_between_and_beyond_the_nodes() {
        let e = |h: f64| 0.020 * (-h / 11_100.0).exp();
        let rows: Vec<(f64, f64)> = (0..=150)
            .map(|k| (1000.0 * k as f64, e(1000.0 * k as f64)))
            .collect();
        let t = Table::new(&data(&rows), 1.0, 0.0);
        for k in -200..4000 {
            let h = 73.3 * k as f64;
            let rel = t.density(h) / e(h) - 1.0;
            assert!(rel.abs() < 1e-12, "{h}: {rel:e}");
            assert!((t.inv_scale_height(h) * 11_100.0 - 1.0).abs() < 1e-9);
        }
    }

    /// Log-linear between two nodes, the shift moves the profile up, the bracket is found
    /// wherever the query falls (compared with a linear scan).
    #[test]
    fn interpolation_shift_and_bracket() {
        let rows = [
            (0.0, 1.0),
            (10.0, 0.01),
            (10.5, 0.005),
            (100.0, 1e-4),
            (1e4, 1e-9),
        ];
        let t = Table::new(&data(&rows), 1.0, 0.0);
        assert!((t.density(5.0) - 0.1).abs() < 1e-15);
        let up = Table::new(&data(&rows), 1.0, 3.0);
        for h in [-5.0, 0.0, 4.0, 10.2, 10.5, 50.0, 999.0, 2e4] {
            assert_eq!(up.density(h + 3.0), t.density(h), "shifted at {h}");
            let scan = (0..rows.len() - 1)
                .rfind(|&i| i == 0 || rows[i].0 <= h)
                .unwrap()
                .min(rows.len() - 2);
            assert_eq!(t.segment(h), scan, "bracket of {h}");
        }
    }

    #[test]
    fn temperature_is_linear_and_held_at_the_ends() {
        let text = "altitude_m,density_kg_per_m3,temperature_k\n0,1e-2,200\n1000,1e-3,100\n";
        let d = ProfileData::parse(text, Path::new("t.csv")).unwrap();
        let t = Table::new(&d, 1.0, 0.0);
        assert_eq!(t.temperature(500.0), Some(150.0));
        assert_eq!(t.temperature(-1.0), Some(200.0));
        assert_eq!(t.temperature(5e3), Some(100.0));
    }
}
