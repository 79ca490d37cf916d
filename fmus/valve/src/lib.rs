//! Solenoid directional valve FMU (modelIdentifier `valve`): the paper's
//! DPa, a 5/3 spring-centred pressure-centre valve with two solenoids
//! (`configuration = 0`), and DPf, a 3/2 single-solenoid spring-return valve
//! (`configuration = 1`). Eqs. 1-9 and Figs. 6, 8, 9, 11 of the paper.
//!
//! Where to find what:
//! - `physics/electromagnet.rs`: eqs. 2 and 3 (magnetic and electric
//!   circuit, saturation of Fig. 8), the pull force of eq. 1, the closed
//!   forms of eqs. 19-30;
//! - `physics/spool.rs`: eq. 1, the spool's motion: springs, friction, end
//!   stops, modes;
//! - `physics/metering.rs`: eqs. 4-9, flow sections of the four edges;
//! - `physics/valve.rs`: all of it as one ODE system with state events
//!   (tests against the closed forms in `physics/valve/tests.rs`);
//! - `fmu.rs`: the FMU variables and parameter checks (thin glue);
//! - `fmu/`: the shell crate that exports it as the FMU (`export_fmu!`);
//!   this crate itself is a plain library, linkable next to the others.
//!
//! # Default design: why t_1 ≈ 8 ms and full opening ≈ 15 ms at 24 V
//!
//! The paper gives no coil data (a commercial valve); these are chosen
//! (assumptions, plausible for a small 24 V valve solenoid of ~5 W):
//! R = 116 Ω, N = 7350, A = 5.0e-5 m² (pole Ø 8 mm), d = 3.0 mm,
//! l_c = 50 mm, μ_r = 1000, α = 0.2, B_s = 0.7 T, m_r = 12 g,
//! F_0,arc = 1.7 N, k_arc = 300 N/m, F_fe = 0.25 N, z_max = 1.6 mm.
//!
//! - Eq. 20: q = R (l_c/μ_r + d) / (μ0 A N² (1+α)) = 86.9 1/s, τ = 1/q = 11.5 ms
//!   (L0 = μ0 A N²/(l_c/μ_r + d) = 1.11 H); steady current u/R = 0.207 A.
//! - Pull-in flux φ0 = sqrt(2 μ0 A F_0), F_0 = F_0,arc + F_fe = 1.95 N:
//!   φ0 = 1.565e-5 Wb (0.31 T). The z = 0 steady flux p·u/q = 3.13e-5 Wb is
//!   2.0·φ0, below φ_s = B_s·A = 3.5e-5 Wb, so eqs. 23-26 hold up to t_1.
//! - Eq. 26: t_1 = (1/q)·ln(p u/(p u - q φ0)) = τ·ln(2.0) = 7.97 ms.
//! - Eqs. 29-30: β1 = p u - q φ0 = 1.36e-3 Wb/s, α3 = n φ0 β1/3 = 4.7e3 m/s³
//!   (n = 1/(2 μ0 A m_r)). The cubic alone would reach z_n = 0.667 mm at
//!   t_1 + 5.2 ms; the ODE, with the flux still rising and the gap closing,
//!   reaches z_n at 13.2 ms, the exhaust edge opens at the overlap 0.8 mm
//!   (13.6 ms), is fully open at 0.8 + 0.667 mm (14.8 ms) and the spool is
//!   on its stop at 15.1 ms. φ_ss/φ0 = 2 also cancels the first correction
//!   to eq. 30 (the α4 term is ∝ β1 - q φ0 = q (φ_ss - 2 φ0)), and
//!   ω² = k_arc/m_r is small enough (ω² t²/20 ≈ 1 % at z = 0.2 z_n) for the
//!   cubic to hold within ~1.5 % there.
//! - Released (u = 0, coil shorted by the driver's clamp diode): the flux
//!   decays with L(z_max)/R ≈ 2.1·τ; the spool leaves its stop ≈ 20 ms after
//!   the voltage drops and the sections are back ≈ 28 ms after it, a
//!   catalogue-like "off" time. A smaller residual gap d - z_max would hold
//!   harder but release much later (≈ 70 ms at d = 2 mm).
//!
//! Assumptions (also at the code they concern): A-EM1 saturation zone with
//! slope μ0 μ_r,sat (μ_r,sat = 1) instead of Fig. 8's flat line; A-EM2 the
//! two solenoids are identical; A-EM3 B_s is referred to the pole area A
//! (the saturating section of the flux path is thinner than the pole: hence
//! 0.7 T, not the ~1.5 T of solid iron); A-SP1 no flow (axial) force; A-SP2
//! inelastic end stops; A-SP3 a spool returning to the centre of the 5/3
//! valve is held there (its ~0.5 mm overshoot against the other spring's
//! preload is neglected); A-SP4 static friction = Coulomb friction; A-ME1
//! every section follows eq. 5/6's linear law up to z_n and is the port
//! section π d_n²/4 beyond (no discharge-coefficient or curtain/port
//! mixing effects); A-ME2 the 5/3 valve's edges are mirror images, the
//! supply edges fully open at the centre (pressure centre).

pub mod fmu;
pub mod physics;

pub use fmu::Valve;
