// Gas–particle drag closures as pure functions (docs/model.md §4). SI units throughout.
//
// Convention (the one of Link et al. 2005/2007 and of the Kuipers group): the interphase momentum
// exchange coefficient β (kg m⁻³ s⁻¹) is such that the drag force per unit mixture volume is
// β (u_f − v_p), and the drag on one particle of volume V_p is
//     F_d = V_p β / ε_p (u_f − v_p).
// For the closures from simulations of fixed arrays (Koch–Hill, Beetstra) β is written through
// the dimensionless total force F (normalised by the Stokes drag at the superficial velocity):
//     β = 18 μ_f ε_f² ε_p / d_p² · F(ε_p, Re_p),   Re_p = ε_f ρ_f |u_f − v_p| d_p / μ_f,
// so that an isolated sphere (ε_p → 0, Re → 0) feels F_d = 3π μ d (u_f − v_p). Beetstra's F is
// the drag alone (ε_f times the total force), so there β = 18 μ_f ε_f ε_p / d_p² · F · poly.
//
// References:
//  - D. L. Koch, R. J. Hill, Annu. Rev. Fluid Mech. 33 (2001) 619–647 (as corrected in
//    docs/model.md §4: F = F0 + ½ F3 Re with Re on the diameter).
//  - R. Beetstra, M. A. van der Hoef, J. A. M. Kuipers, AIChE J. 53 (2007) 489–501: the
//    monodisperse F(φ, Re) (Re on the superficial velocity ε_f |u_f − v_p|) and, for a
//    polydisperse bed, F_i = (ε y_i + φ y_i² + 0.064 ε y_i³) F(φ, ⟨Re⟩) with y_i = d_i/⟨d⟩,
//    ⟨d⟩ the Sauter mean Σ d³/Σ d² and ⟨Re⟩ the Reynolds number on ⟨d⟩ (the form the MFIX
//    code implements; the factor is not checked against the paper itself). The factor is applied
//    divided by its value at y = 1, 1 + 0.064 ε, so that y = 1 is exactly the monodisperse law.
//    The coupling sets y from the local diameter moments (coupling/exchange.hpp).
//  - D. Gidaspow, Multiphase Flow and Fluidization (1994): Ergun (1952) for ε_f < 0.8, Wen & Yu
//    (1966) above.
//  - L. Schiller, A. Naumann, Z. Ver. Dtsch. Ing. 77 (1933) 318: C_D = 24/Re (1 + 0.15 Re^0.687)
//    for Re < 1000, 0.44 above (single sphere, no voidage correction).
#pragma once

namespace spoutdem::closures {

/// The drag closures of this header (the manifest's /gas/drag_model).
enum class DragModel { koch_hill, beetstra, wen_yu_ergun, schiller_naumann };

/// The local state a closure sees. eps_f in (0, 1], slip = |u_f − v_p| ≥ 0.
struct DragState {
  double eps_f;  ///< gas volume fraction
  double d_p;    ///< particle diameter (m)
  double slip;   ///< |u_f − v_p| (m/s)
  double rho_f;  ///< gas density at the particle (kg/m³)
  double mu_f;   ///< gas dynamic viscosity (Pa s)
  /// d_p / ⟨d⟩, ⟨d⟩ the local Sauter mean Σ d³ / Σ d²: Beetstra's polydisperse factor and
  /// ⟨Re⟩ = Re_p / y (1: monodisperse; the other closures ignore it).
  double y = 1.0;
};

/// Re_p = ε_f ρ_f |u_f − v_p| d_p / μ_f.
double reynolds(const DragState& s);

/// Koch–Hill dimensionless force F = F0(ε_p) + ½ F3(ε_p) Re.
double koch_hill_force(double eps_p, double re);
/// Beetstra et al. monodisperse dimensionless force F(φ, Re), Re on the superficial velocity.
double beetstra_force(double eps_p, double re);
/// Schiller–Naumann single-sphere drag coefficient.
double schiller_naumann_cd(double re);

/// β of each closure (kg m⁻³ s⁻¹).
double beta_koch_hill(const DragState& s);
double beta_beetstra(const DragState& s);
double beta_gidaspow(const DragState& s);
double beta_schiller_naumann(const DragState& s);
double beta(DragModel model, const DragState& s);

/// Drag force on one particle per unit slip, V_p β / ε_p (kg/s): F_d = this × (u_f − v_p).
/// Finite as ε_p → 0 (evaluated without dividing by ε_p).
double particle_drag_coefficient(DragModel model, const DragState& s);

/// Terminal settling velocity of one sphere (ε_f = 1) under gravity g: the root of
/// particle_drag_coefficient · u = (ρ_p − ρ_f) V_p g, by bracketed Newton (relative 1e-13).
double terminal_velocity(DragModel model, double d_p, double rho_p, double rho_f, double mu_f,
                         double g);

/// Closed form for Koch–Hill in the dilute limit (docs/verification.md §3):
/// u_t = (−1 + √(1 + 4 a u_St))/(2a), a = F3(0) ρ_f d / (2 μ_f),
/// u_St = (ρ_p − ρ_f) g d² / (18 μ_f).
double terminal_velocity_koch_hill_closed_form(double d_p, double rho_p, double rho_f, double mu_f,
                                               double g);

}  // namespace spoutdem::closures
