//! Flow sections of the metering edges as functions of the spool position
//! z (eqs. 4-9, Fig. 6).
//!
//! The paper's valve has one edge that closes as the spool moves,
//! S = π·d_s·(z_n - z) (eq. 5), and one that opens after the overlap
//! (l_s + l_a)/2, S = π·d_s·(z - (l_s + l_a)/2) (eq. 6), with the nominal
//! opening z_n = d_n²/(4·d_s) (eq. 9) at which the annular curtain π·d_s·z
//! equals the port section π·d_n²/4 (eq. 4). Here every edge is
//! `section = π·d_n²/4 · clamp(opening / z_n, 0, 1)`: the paper's linear law
//! between closed and z_n, zero below (never negative), and the port
//! section above (the port, not the curtain, limits the flow: never above
//! the nominal section). The times t*, t_n of eqs. 7-8 are not needed: the
//! spool position comes from the spool ODE, not from a time law.
//!
//! 5/3 pressure centre (DPa), z in [-z_max, z_max], positive z towards
//! solenoid 1:
//!
//! | edge          | opening   | z = 0  | z = +z_max | z = -z_max |
//! |---------------|-----------|--------|------------|------------|
//! | supply -> 1   | z_n + z   | open   | open       | closed     |
//! | 1 -> exhaust  | -z - ov   | closed | closed     | open       |
//! | supply -> 2   | z_n - z   | open   | closed     | open       |
//! | 2 -> exhaust  | z - ov    | closed | open       | closed     |
//!
//! 3/2 normally closed (DPf), z in [0, z_max]: port -> exhaust closes as
//! eq. 5 (opening z_n - z), supply -> port opens after the overlap as
//! eq. 6 (opening z - ov).
//!
//! Catalogue valves are rated by the sonic conductance C of ISO 6358
//! [m³/(s·Pa)], not by a port diameter. Given one (a positive
//! [`Metering::conductance`]), the fully open section is the section with the same choked flow,
//! S = C·ρ_0·√T_0/K (ISO 8778 air, K of eq. 11 for air): the spool law
//! above is kept, scaled to it. The cylinder applies the flow law (its
//! `flow_law`, `b`, `m_iso`) to whichever section it gets.

use serde::{Deserialize, Serialize};

/// Geometry of the metering edges.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metering {
    /// Nominal (port) diameter d_n [m].
    pub nominal_diameter: f64,
    /// Spool diameter d_s [m].
    pub spool_diameter: f64,
    /// Land length l_s of eq. 6 [m].
    pub land_length: f64,
    /// Port (annulus) length l_a of eq. 6 [m].
    pub port_length: f64,
    /// Catalogue sonic conductance C of a fully open edge [m³/(s·Pa)];
    /// 0: the geometric section π·d_n²/4.
    pub conductance: f64,
}

/// ρ_0·√T_0/K [m²·s·Pa/m³]: the section of a unit
/// sonic conductance, with ISO 8778 reference air (ρ_0 = 1.185 kg/m³,
/// T_0 = 293.15 K) and eq. 11's K = 0.04042 √K·s/m for air (the
/// cylinder's default).
pub const SECTION_PER_CONDUCTANCE: f64 = 1.185 * 17.121_623_754_772_79 / 0.04042;

/// The four sections the cylinder needs [m2].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Sections {
    pub supply_1: f64,
    pub exhaust_1: f64,
    pub supply_2: f64,
    pub exhaust_2: f64,
}

impl Metering {
    /// Nominal opening z_n = d_n²/(4 d_s) (eq. 9) [m].
    pub fn nominal_opening(&self) -> f64 {
        self.nominal_diameter * self.nominal_diameter / (4.0 * self.spool_diameter)
    }

    /// Overlap (l_s + l_a)/2 of eq. 6 [m]: travel before an exhaust edge opens.
    pub fn overlap(&self) -> f64 {
        0.5 * (self.land_length + self.port_length)
    }

    /// Nominal section π d_n²/4 (eq. 4) [m2], or the section of the
    /// catalogue conductance when one is given.
    pub fn nominal_section(&self) -> f64 {
        if self.conductance > 0.0 {
            self.conductance * SECTION_PER_CONDUCTANCE
        } else {
            std::f64::consts::PI * self.nominal_diameter * self.nominal_diameter / 4.0
        }
    }

    /// Section of one edge opened by `opening` [m] (negative: closed, with
    /// that much overlap left).
    pub fn edge(&self, opening: f64) -> f64 {
        self.nominal_section() * (opening / self.nominal_opening()).clamp(0.0, 1.0)
    }

    /// Slope d(section)/d(opening) of [`Self::edge`] on the side the
    /// opening moves into (`direction`'s sign): the linear law's inside
    /// (0, z_n), zero where the edge is closed or fully open. On a corner
    /// the side matters: an edge at zero that opens has the full slope.
    pub fn edge_slope(&self, opening: f64, direction: f64) -> f64 {
        let zn = self.nominal_opening();
        let above_closed = opening > 0.0 || (opening == 0.0 && direction > 0.0);
        let below_open = opening < zn || (opening == zn && direction < 0.0);
        if above_closed && below_open {
            self.nominal_section() / zn
        } else {
            0.0
        }
    }

    /// Rate of [`Self::edge`] when the opening changes at `rate` [m/s].
    pub fn edge_rate(&self, opening: f64, rate: f64) -> f64 {
        self.edge_slope(opening, rate) * rate
    }

    /// Second time derivative of [`Self::edge`] when the opening changes
    /// at `rate` [m/s] with acceleration `acceleration` [m/s²]: the edge is
    /// linear in the opening, so only the acceleration bends it (no
    /// d²S/dz² term away from the corners). At rest on a corner, the side
    /// is the one the acceleration moves it into.
    pub fn edge_acceleration(&self, opening: f64, rate: f64, acceleration: f64) -> f64 {
        let direction = if rate != 0.0 { rate } else { acceleration };
        self.edge_slope(opening, direction) * acceleration
    }

    /// d(section)/dz of each edge of [`Self::five_three`] at `z`, on the
    /// side the spool moves into (`dz`'s sign, or `ddz`'s from rest): any
    /// time derivative of a section is this times the same derivative of z
    /// (the edges are linear in z).
    pub fn five_three_slopes(&self, z: f64, dz: f64, ddz: f64) -> Sections {
        let (zn, ov) = (self.nominal_opening(), self.overlap());
        let dir = if dz != 0.0 { dz } else { ddz };
        Sections {
            supply_1: self.edge_slope(zn + z, dir),
            exhaust_1: -self.edge_slope(-z - ov, -dir),
            supply_2: -self.edge_slope(zn - z, -dir),
            exhaust_2: self.edge_slope(z - ov, dir),
        }
    }

    /// d(section)/dz of each edge of [`Self::three_two`], as
    /// [`Self::five_three_slopes`].
    pub fn three_two_slopes(&self, z: f64, dz: f64, ddz: f64) -> Sections {
        let (zn, ov) = (self.nominal_opening(), self.overlap());
        let dir = if dz != 0.0 { dz } else { ddz };
        Sections {
            supply_1: self.edge_slope(z - ov, dir),
            exhaust_1: -self.edge_slope(zn - z, -dir),
            supply_2: 0.0,
            exhaust_2: 0.0,
        }
    }

    /// Rates of [`Self::five_three`] at `z` moving at `dz`.
    pub fn five_three_rate(&self, z: f64, dz: f64) -> Sections {
        let (zn, ov) = (self.nominal_opening(), self.overlap());
        Sections {
            supply_1: self.edge_rate(zn + z, dz),
            exhaust_1: self.edge_rate(-z - ov, -dz),
            supply_2: self.edge_rate(zn - z, -dz),
            exhaust_2: self.edge_rate(z - ov, dz),
        }
    }

    /// Second time derivatives of [`Self::five_three`] at `z` moving at
    /// `dz` with acceleration `ddz`.
    pub fn five_three_acceleration(&self, z: f64, dz: f64, ddz: f64) -> Sections {
        let (zn, ov) = (self.nominal_opening(), self.overlap());
        Sections {
            supply_1: self.edge_acceleration(zn + z, dz, ddz),
            exhaust_1: self.edge_acceleration(-z - ov, -dz, -ddz),
            supply_2: self.edge_acceleration(zn - z, -dz, -ddz),
            exhaust_2: self.edge_acceleration(z - ov, dz, ddz),
        }
    }

    /// Rates of [`Self::three_two`] at `z` moving at `dz`.
    pub fn three_two_rate(&self, z: f64, dz: f64) -> Sections {
        let (zn, ov) = (self.nominal_opening(), self.overlap());
        Sections {
            supply_1: self.edge_rate(z - ov, dz),
            exhaust_1: self.edge_rate(zn - z, -dz),
            supply_2: 0.0,
            exhaust_2: 0.0,
        }
    }

    /// Second time derivatives of [`Self::three_two`] at `z` moving at
    /// `dz` with acceleration `ddz`.
    pub fn three_two_acceleration(&self, z: f64, dz: f64, ddz: f64) -> Sections {
        let (zn, ov) = (self.nominal_opening(), self.overlap());
        Sections {
            supply_1: self.edge_acceleration(z - ov, dz, ddz),
            exhaust_1: self.edge_acceleration(zn - z, -dz, -ddz),
            supply_2: 0.0,
            exhaust_2: 0.0,
        }
    }

    /// 5/3 pressure-centre valve at spool position `z`.
    pub fn five_three(&self, z: f64) -> Sections {
        let (zn, ov) = (self.nominal_opening(), self.overlap());
        Sections {
            supply_1: self.edge(zn + z),
            exhaust_1: self.edge(-z - ov),
            supply_2: self.edge(zn - z),
            exhaust_2: self.edge(z - ov),
        }
    }

    /// 3/2 valve at spool position `z`: supply -> port in `supply_1`,
    /// port -> exhaust in `exhaust_1`, the others 0.
    pub fn three_two(&self, z: f64) -> Sections {
        let (zn, ov) = (self.nominal_opening(), self.overlap());
        Sections {
            supply_1: self.edge(z - ov),
            exhaust_1: self.edge(zn - z),
            supply_2: 0.0,
            exhaust_2: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::valve::ValveParams;

    fn metering() -> Metering {
        ValveParams::default().metering
    }

    #[test]
    fn a_catalogue_conductance_sets_the_open_section_and_keeps_the_spool_law() {
        // √T_0 written as a constant: check it, and the rule S [mm²] =
        // 5.02·C [dm³/(s·bar)].
        assert!((17.121_623_754_772_79f64 - 293.15f64.sqrt()).abs() < 1e-13);
        let geometric = metering();
        // the paper's 4 mm port: C = 2.503e-8 m³/(s·Pa) = 2.5 dm³/(s·bar)
        let c = geometric.nominal_section() / SECTION_PER_CONDUCTANCE;
        assert!((c - 2.503e-8).abs() < 1e-11, "{c}");
        let rated = Metering {
            conductance: 1e-8,
            ..geometric
        };
        assert!((rated.nominal_section() - 5.02e-6).abs() < 0.005e-6);
        // the same spool travel opens it; the sections scale
        let (zn, ov) = (geometric.nominal_opening(), geometric.overlap());
        assert_eq!(rated.nominal_opening(), zn);
        let ratio = rated.nominal_section() / geometric.nominal_section();
        for z in [-0.9 * zn, -0.3 * zn, 0.0, 0.5 * zn, ov + 0.4 * zn, 2.0 * zn] {
            let (a, b) = (all(&geometric.five_three(z)), all(&rated.five_three(z)));
            for k in 0..4 {
                assert!(
                    (b[k] - ratio * a[k]).abs() <= 1e-15 * a[k].max(1e-12),
                    "z = {z}"
                );
            }
        }
    }

    fn all(s: &Sections) -> [f64; 4] {
        [s.supply_1, s.exhaust_1, s.supply_2, s.exhaust_2]
    }

    #[test]
    fn nominal_section_is_the_curtain_at_z_n() {
        // Eq. 9 is the condition π d_s z_n = π d_n²/4.
        let m = metering();
        let curtain = std::f64::consts::PI * m.spool_diameter * m.nominal_opening();
        assert!((curtain - m.nominal_section()).abs() < 1e-15);
        assert!(
            (m.nominal_section() - 12.566e-6).abs() < 1e-9,
            "d_n = 4 mm: {}",
            m.nominal_section()
        );
    }

    #[test]
    fn linear_part_is_eqs_5_and_6() {
        let m = metering();
        let (zn, ov) = (m.nominal_opening(), m.overlap());
        let pi_ds = std::f64::consts::PI * m.spool_diameter;
        let z = 0.3 * zn;
        let s = m.five_three(z);
        assert!((s.supply_2 - pi_ds * (zn - z)).abs() < 1e-15, "eq. 5");
        let z = ov + 0.4 * zn;
        let s = m.five_three(z);
        assert!((s.exhaust_2 - pi_ds * (z - ov)).abs() < 1e-15, "eq. 6");
    }

    #[test]
    fn sections_are_bounded_and_continuous() {
        let m = metering();
        let a_n = m.nominal_section();
        let dz = 1e-9;
        let z_max = 2.0e-3;
        let n = 4000;
        for k in 0..=n {
            let z = -z_max + 2.0 * z_max * k as f64 / n as f64;
            for (a, b) in [
                (m.five_three(z), m.five_three(z + dz)),
                (m.three_two(z.abs()), m.three_two(z.abs() + dz)),
            ] {
                for (x, y) in all(&a).into_iter().zip(all(&b)) {
                    assert!((0.0..=a_n).contains(&x), "section {x} at z = {z}");
                    // Lipschitz with the curtain slope π d_s: no jumps.
                    assert!(
                        (x - y).abs()
                            <= std::f64::consts::PI * m.spool_diameter * dz * (1.0 + 1e-9)
                    );
                }
            }
        }
    }

    #[test]
    fn five_three_switching_positions() {
        let m = metering();
        let a_n = m.nominal_section();
        let full = m.overlap() + m.nominal_opening();
        let stroke = ValveParams::default().spool.stroke;
        assert!(stroke > full, "the default stroke opens the exhaust fully");
        assert_eq!(
            all(&m.five_three(0.0)),
            [a_n, 0.0, a_n, 0.0],
            "pressure centre"
        );
        assert_eq!(
            all(&m.five_three(stroke)),
            [a_n, 0.0, 0.0, a_n],
            "u1: supply->1, 2->exhaust"
        );
        assert_eq!(
            all(&m.five_three(-stroke)),
            [0.0, a_n, a_n, 0.0],
            "u2: supply->2, 1->exhaust"
        );
        // Positive overlap: supply->2 has closed before 2->exhaust opens.
        let zn = m.nominal_opening();
        assert!(m.overlap() > zn);
        for k in 0..=100 {
            let z = full * k as f64 / 100.0;
            let s = m.five_three(z);
            assert!(
                s.supply_2 == 0.0 || s.exhaust_2 == 0.0,
                "cross flow at z = {z}"
            );
        }
    }

    #[test]
    fn five_three_is_mirror_symmetric() {
        let m = metering();
        for k in 0..=50 {
            let z = 2.0e-3 * k as f64 / 50.0;
            let (p, q) = (m.five_three(z), m.five_three(-z));
            assert_eq!((p.supply_1, p.exhaust_1), (q.supply_2, q.exhaust_2));
            assert_eq!((p.supply_2, p.exhaust_2), (q.supply_1, q.exhaust_1));
        }
    }

    #[test]
    fn three_two_opens_and_closes_its_port() {
        let m = metering();
        let a_n = m.nominal_section();
        let stroke = ValveParams::default().spool.stroke;
        assert_eq!(
            all(&m.three_two(0.0)),
            [0.0, a_n, 0.0, 0.0],
            "off: port to exhaust"
        );
        assert_eq!(
            all(&m.three_two(stroke)),
            [a_n, 0.0, 0.0, 0.0],
            "on: supply to port"
        );
    }

    #[test]
    fn section_acceleration_is_the_second_difference_of_the_section() {
        // z(t) = z0 + v t + a t²/2 through the linear part of each edge:
        // the section's second difference over ±δ is its second derivative
        // (exact for a quadratic up to rounding), and zero where the edge
        // is closed or fully open.
        let m = metering();
        let (zn, ov) = (m.nominal_opening(), m.overlap());
        let (v, a, dt) = (0.3, 400.0, 1e-6);
        let z_at = |z0: f64, t: f64| z0 + v * t + 0.5 * a * t * t;
        for z0 in [
            -0.5 * zn,
            0.4 * zn,
            ov + 0.3 * zn,
            -ov - 0.6 * zn,
            2.0 * (ov + zn),
        ] {
            let f = |t: f64| all(&m.five_three(z_at(z0, t)));
            let g = |t: f64| all(&m.three_two(z_at(z0, t)));
            let (d5, d3) = (
                all(&m.five_three_acceleration(z0, v, a)),
                all(&m.three_two_acceleration(z0, v, a)),
            );
            for (exact, s) in [(d5, &f as &dyn Fn(f64) -> [f64; 4]), (d3, &g)] {
                let (lo, mid, hi) = (s(-dt), s(0.0), s(dt));
                for k in 0..4 {
                    let second = (hi[k] - 2.0 * mid[k] + lo[k]) / (dt * dt);
                    assert!(
                        (second - exact[k]).abs() <= 1e-4 * m.nominal_section() / zn * a,
                        "edge {k} at z = {z0}: {second} vs {}",
                        exact[k]
                    );
                }
            }
        }
        // The slopes are the same law: rate = slope·dz, acceleration =
        // slope·ddz.
        for z0 in [-0.5 * zn, 0.4 * zn, ov + 0.3 * zn] {
            let (k5, k3) = (
                all(&m.five_three_slopes(z0, v, a)),
                all(&m.three_two_slopes(z0, v, a)),
            );
            let (r5, r3) = (
                all(&m.five_three_rate(z0, v)),
                all(&m.three_two_rate(z0, v)),
            );
            let (a5, a3) = (
                all(&m.five_three_acceleration(z0, v, a)),
                all(&m.three_two_acceleration(z0, v, a)),
            );
            for k in 0..4 {
                assert!((k5[k] * v - r5[k]).abs() <= 1e-15 && (k3[k] * v - r3[k]).abs() <= 1e-15);
                assert!((k5[k] * a - a5[k]).abs() <= 1e-12 && (k3[k] * a - a3[k]).abs() <= 1e-12);
            }
        }
        // Opening from zero at rest: the acceleration picks the side.
        assert!(m.edge_acceleration(0.0, 0.0, a) > 0.0);
        assert_eq!(m.edge_acceleration(0.0, 0.0, -a), 0.0);
        assert_eq!(m.edge_acceleration(0.0, -v, a), 0.0);
    }
}
