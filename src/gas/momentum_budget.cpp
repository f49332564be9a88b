// The gas momentum budget of one step (GasMomentumBudget, issue 5): the same discrete terms as
// the update in GasSolver::step, the volume terms in one pass over the unknown faces and the
// boundary terms over the sides' control-volume faces. Impulses in N s.
#include <algorithm>
#include <cmath>

#include "face_value.hpp"
#include "spoutdem/gas/gas_solver.hpp"

namespace spoutdem::gas {

using detail::face_value;

Vec3 GasMomentumBudget::pressure_boundary() const {
  Vec3 s = Vec3::Zero();
  for (const Side& side : sides) s += side.pressure;
  return s;
}

Vec3 GasMomentumBudget::stress_boundary() const {
  Vec3 s = Vec3::Zero();
  for (const Side& side : sides) s += side.stress;
  return s;
}

Vec3 GasMomentumBudget::convection_boundary() const {
  Vec3 s = Vec3::Zero();
  for (const Side& side : sides) s += side.convection;
  return s;
}

Vec3 GasMomentumBudget::forces() const {
  return pressure_boundary() + stress_boundary() + convection_boundary() + pressure_solids +
         gravity + drag;
}

/// What the budget of face family d reads besides the cell fields: its unknown faces, u^n, u^{n+1},
/// the mass fluxes and the particle side on its faces, and the transverse axes.
struct GasSolver::BudgetFamily {
  int d, lo, hi;           ///< unknown faces lo..hi along d
  const grid::Field* u0f;  ///< u^n, with the ghosts the predictor read
  const double* u0;
  const double* u1;  ///< u^{n+1}
  const double* md;  ///< the mass fluxes of the family
  const double* beta;
  const double* vp;
  std::ptrdiff_t sd, cd;  ///< strides along d in a face and a cell field
  double hd, ad, gd;      ///< h_d, the face area V / h_d, g_d
  double inv_hd, half_inv_hd;
  struct Transverse {
    int t;
    const double* ut;  // u^n of family t
    const double* mt;  // its mass fluxes
    std::ptrdiff_t so, tt, td, ct;
    double ht, half_inv_ht;
  };
  std::array<Transverse, 2> tr;
  int ntr;
  std::array<int, 3> ext, rlo, rhi;  ///< the family's faces; the box of its unknown faces
};

GasMomentumBudget GasSolver::momentum_budget(double dt, const GasStepInput& in) {
  GasMomentumBudget b;
  const double* m1 = budget_end_masses();
  for (int d = 0; d < 3; ++d) {
    const auto [lo, hi] = unknown_range_[d];
    if (lo > hi) continue;
    const BudgetFamily f = budget_family(d, in);
    double scale = budget_volume_terms(f, dt, m1, b);
    budget_side_terms(f, dt, b, scale);
    b.scale[d] = scale;
  }
  return b;
}

const double* GasSolver::budget_end_masses() {
  const auto& n = grid_.cells();
  // M^{n+1} = eps_f^{n+1} rho^{n+1} at the cells, with the ghosts the next step gives eps rho
  // (residual_ is scratch here: the diagnostics rewrite it).
  if (ideal_) {
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const std::size_t c = residual_.index(i, j, k);
          residual_[c] = eps_n_[c] * (rho_[c] + psi_ * dp_[c]);
        }
    fill_cell_ghosts(residual_);
  }
  return ideal_ ? residual_.data().data() : erho_n_.data().data();
}

GasSolver::BudgetFamily GasSolver::budget_family(int d, const GasStepInput& in) const {
  const double vol = grid_.cell_volume();
  BudgetFamily f{};
  f.d = d;
  f.lo = unknown_range_[d][0];
  f.hi = unknown_range_[d][1];
  const grid::Field& u0f = ustar_[d];  // u^n, with the ghosts the predictor read
  f.u0f = &u0f;
  f.u0 = u0f.data().data();
  f.u1 = u_[d].data().data();
  f.md = mflux_[d].data().data();
  f.beta = in.beta[d].data().data();
  f.vp = in.particle_velocity[d].data().data();
  f.sd = u0f.stride(d);
  f.cd = eps_n_.stride(d);
  f.hd = grid_.h(d);
  f.ad = vol / f.hd;
  f.gd = params_.gravity_m_s2[d];
  f.ntr = 0;
  for (int t = 0; t < 3; ++t) {
    if (t == d || collapsed_[t]) continue;
    f.tr[static_cast<std::size_t>(f.ntr++)] = {t,
                                               ustar_[t].data().data(),
                                               mflux_[t].data().data(),
                                               u0f.stride(t),
                                               ustar_[t].stride(t),
                                               ustar_[t].stride(d),
                                               eps_n_.stride(t),
                                               grid_.h(t),
                                               0.5 / grid_.h(t)};
  }
  f.inv_hd = 1.0 / f.hd;
  f.half_inv_hd = 0.5 / f.hd;
  f.ext = u0f.interior();
  f.rlo = {0, 0, 0};
  f.rhi = {f.ext[0] - 1, f.ext[1] - 1, f.ext[2] - 1};
  f.rlo[d] = f.lo;
  f.rhi[d] = f.hi;
  return f;
}

double GasSolver::budget_volume_terms(const BudgetFamily& f, double dt, const double* m1,
                                      GasMomentumBudget& b) const {
  const bool conservative = params_.conservative_convection;
  const double vol = grid_.cell_volume();
  const double* mo = erho_o_.data().data();
  const double* er_n = erho_n_.data().data();
  const double* en = eps_n_.data().data();
  const double* pp = p_.data().data();
  const double* dq = dp_.data().data();
  const std::ptrdiff_t sd = f.sd, cd = f.cd;
  const double gd = f.gd, inv_hd = f.inv_hd, half_inv_hd = f.half_inv_hd, dt_vol = dt * vol;
  const auto& rlo = f.rlo;
  const auto& rhi = f.rhi;

  // One pass over the unknown faces (face masses: means of the two cells).
  double change = 0.0, grav = 0.0, drag = 0.0, solids = 0.0, defect = 0.0, scale = 0.0;
  for (int k = rlo[2]; k <= rhi[2]; ++k)
    for (int j = rlo[1]; j <= rhi[1]; ++j) {
      const std::ptrdiff_t f0 = static_cast<std::ptrdiff_t>(f.u0f->index(rlo[0], j, k));
      const std::ptrdiff_t c0 = static_cast<std::ptrdiff_t>(eps_n_.index(rlo[0], j, k));
      std::array<std::ptrdiff_t, 2> b0{};
      for (int q = 0; q < f.ntr; ++q)
        b0[static_cast<std::size_t>(q)] = static_cast<std::ptrdiff_t>(
            ustar_[f.tr[static_cast<std::size_t>(q)].t].index(rlo[0], j, k));
      for (int i = 0; i <= rhi[0] - rlo[0]; ++i) {
        const std::ptrdiff_t fi = f0 + i, cr = c0 + i, cl = cr - cd;
        const double a = f.u0[fi], up = f.u1[fi];
        const double m_old = 0.5 * (mo[cr] + mo[cl]), er = 0.5 * (er_n[cr] + er_n[cl]);
        const double m_nw = 0.5 * (m1[cr] + m1[cl]), e = 0.5 * (en[cr] + en[cl]);
        // The update's -e (grad p^n + grad p'), split into -grad p (to the sides) and this.
        const double gp = ((pp[cr] - pp[cl]) + (dq[cr] - dq[cl])) * inv_hd;
        const double dc = vol * (m_nw * up - m_old * a);
        const double dg = dt_vol * er * gd;
        const double dd = dt_vol * f.beta[fi] * (f.vp[fi] - up);
        const double ds = dt_vol * (1.0 - e) * gp;
        // The control volume's mass-flux divergence, the fluxes as the convection uses them.
        double div_f = (f.md[fi + sd] - f.md[fi - sd]) * half_inv_hd;
        for (int q = 0; q < f.ntr; ++q) {
          const BudgetFamily::Transverse& T = f.tr[static_cast<std::size_t>(q)];
          const std::ptrdiff_t bt = b0[static_cast<std::size_t>(q)] + i;
          div_f += ((T.mt[bt + T.tt] + T.mt[bt + T.tt - T.td]) - (T.mt[bt] + T.mt[bt - T.td])) *
                   T.half_inv_ht;
        }
        const double df =
            vol * ((conservative ? 0.0 : a * (er - m_old + dt * div_f)) + (m_nw - er) * up);
        change += dc;
        grav += dg;
        drag += dd;
        solids += ds;
        defect += df;
        scale += vol * (std::abs(m_nw * up) + std::abs(m_old * a)) + std::abs(dg) + std::abs(dd) +
                 dt_vol * std::abs(gp) + std::abs(df);
      }
    }
  const int d = f.d;
  b.change[d] = change;
  b.gravity[d] = grav;
  b.drag[d] = drag;
  b.pressure_solids[d] = solids;
  b.continuity_defect[d] = defect;
  return scale;
}

void GasSolver::budget_side_terms(const BudgetFamily& f, double dt, GasMomentumBudget& b,
                                  double& scale) const {
  const auto& n = grid_.cells();
  const double mu = params_.viscosity_Pa_s, p_ref = params_.outlet_pressure_Pa;
  const bool tvd = params_.convection == ConvectionScheme::tvd;
  const double vol = grid_.cell_volume();
  const double* eo = eps_o_.data().data();
  const double* dv = div_.data().data();
  const double* pp = p_.data().data();
  const double* dq = dp_.data().data();
  const int d = f.d, lo = f.lo, hi = f.hi;
  const grid::Field& u0f = *f.u0f;
  const double* u0 = f.u0;
  const double* md = f.md;
  const std::ptrdiff_t sd = f.sd, cd = f.cd;
  const double hd = f.hd, ad = f.ad;
  const auto& ext = f.ext;

  // The predictor's control-volume-face expressions, unchanged, on the faces of the control
  // volumes at the ends of the unknown range along d and the first and last cells across it.
  const auto add = [&](std::size_t side, double cv, double sv, double pv) {
    b.sides[side].convection[d] += cv;
    b.sides[side].stress[d] += sv;
    b.sides[side].pressure[d] += pv;
    scale += std::abs(cv) + std::abs(sv) + std::abs(pv);
  };
  std::array<int, 3> p{};
  const int a1 = d == 0 ? 1 : 0, a2 = d == 2 ? 1 : 2;  // the other two axes
  for (p[a2] = 0; p[a2] < ext[a2]; ++p[a2])
    for (p[a1] = 0; p[a1] < ext[a1]; ++p[a1]) {
      p[d] = lo;
      std::ptrdiff_t fi = static_cast<std::ptrdiff_t>(u0f.index(p));
      std::ptrdiff_t cl = static_cast<std::ptrdiff_t>(eps_n_.index(p)) - cd;
      const double fw = 0.5 * (md[fi - sd] + md[fi]);
      const double pw = face_value(fw, u0[fi - 2 * sd], u0[fi - sd], u0[fi], u0[fi + sd], tvd);
      const double sig_w = mu * (2.0 * (u0[fi] - u0[fi - sd]) / hd - (2.0 / 3.0) * dv[cl]);
      add(static_cast<std::size_t>(2 * d), dt * ad * fw * pw, -dt * ad * eo[cl] * sig_w,
          dt * ad * ((pp[cl] - p_ref) + dq[cl]));
      p[d] = hi;
      fi = static_cast<std::ptrdiff_t>(u0f.index(p));
      const std::ptrdiff_t cr = static_cast<std::ptrdiff_t>(eps_n_.index(p));
      const double fe = 0.5 * (md[fi] + md[fi + sd]);
      const double pe = face_value(fe, u0[fi - sd], u0[fi], u0[fi + sd], u0[fi + 2 * sd], tvd);
      const double sig_e = mu * (2.0 * (u0[fi + sd] - u0[fi]) / hd - (2.0 / 3.0) * dv[cr]);
      add(static_cast<std::size_t>(2 * d + 1), -dt * ad * fe * pe, dt * ad * eo[cr] * sig_e,
          -dt * ad * ((pp[cr] - p_ref) + dq[cr]));
    }
  for (int q = 0; q < f.ntr; ++q) {
    const BudgetFamily::Transverse& T = f.tr[static_cast<std::size_t>(q)];
    const int t = T.t, o = 3 - d - t;  // o: the third axis
    const double at = vol / T.ht;
    const std::ptrdiff_t so = T.so, tt = T.tt, td = T.td, ct = T.ct;
    for (p[o] = 0; p[o] < ext[o]; ++p[o])
      for (p[d] = lo; p[d] <= hi; ++p[d]) {
        p[t] = 0;
        std::ptrdiff_t fi = static_cast<std::ptrdiff_t>(u0f.index(p));
        std::ptrdiff_t cr = static_cast<std::ptrdiff_t>(eps_n_.index(p)), cl = cr - cd;
        std::ptrdiff_t bt = static_cast<std::ptrdiff_t>(ustar_[t].index(p));
        const double fs = 0.5 * (T.mt[bt] + T.mt[bt - td]);
        const double ps = face_value(fs, u0[fi - 2 * so], u0[fi - so], u0[fi], u0[fi + so], tvd);
        const double es = 0.25 * (eo[cr] + eo[cl] + eo[cr - ct] + eo[cl - ct]);
        const double sig_s = mu * ((u0[fi] - u0[fi - so]) / T.ht + (T.ut[bt] - T.ut[bt - td]) / hd);
        add(static_cast<std::size_t>(2 * t), dt * at * fs * ps, -dt * at * es * sig_s, 0.0);
        p[t] = n[t] - 1;
        fi = static_cast<std::ptrdiff_t>(u0f.index(p));
        cr = static_cast<std::ptrdiff_t>(eps_n_.index(p)), cl = cr - cd;
        bt = static_cast<std::ptrdiff_t>(ustar_[t].index(p));
        const double fn = 0.5 * (T.mt[bt + tt] + T.mt[bt + tt - td]);
        const double pn = face_value(fn, u0[fi - so], u0[fi], u0[fi + so], u0[fi + 2 * so], tvd);
        const double e_n = 0.25 * (eo[cr] + eo[cl] + eo[cr + ct] + eo[cl + ct]);
        const double sig_n =
            mu * ((u0[fi + so] - u0[fi]) / T.ht + (T.ut[bt + tt] - T.ut[bt + tt - td]) / hd);
        add(static_cast<std::size_t>(2 * t + 1), -dt * at * fn * pn, dt * at * e_n * sig_n, 0.0);
      }
  }
}

}  // namespace spoutdem::gas
