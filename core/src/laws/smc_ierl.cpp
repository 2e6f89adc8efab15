// The paper's SMC-IERL, eqs. (4), (22), (23), (28): surface s = de + mu1 sig(e)^(m/p) + mu2 sig(e)^(k/l)
// with signed powers, reaching law ds = -K1 s - K2 sat(s) with sat(s) = sign(s) for |s| >= phi, h s
// inside, h = 1/Delta^(alpha/beta), phi = 1/h. The derivative term mu2 (k/l) |e|^(k/l - 1) de is
// singular at e = 0; |e| is floored at eps there (docs/CONTROL.md).
#include <array>

#include "model_based.hpp"
#include "rate_bounds.hpp"

#include "smctune/json_io.hpp"

namespace smctune {
namespace {

double boundary_h(const Gains& g) { return 1.0 / std::pow(g.scalar("Delta"), g.scalar("alpha_over_beta")); }

template <class Arm>
class SmcIerl final : public law_detail::ModelBasedController<Arm> {
  using Base = law_detail::ModelBasedController<Arm>;
  using typename Base::Vec;
  using Base::finish;
  using Base::gain;
  using Base::joints;

 public:
  SmcIerl(const typename Arm::Model& model, const Gains& g)
      : Base(model), mu1_(gain(g, "mu1")), mu2_(gain(g, "mu2")), k1_(gain(g, "K1")), k2_(gain(g, "K2")),
        r1_(g.scalar("m_over_p")), r2_(g.scalar("k_over_l")), eps_(g.scalar("eps")), delta_(g.scalar("Delta")),
        ab_(g.scalar("alpha_over_beta")), h_(boundary_h(g)), log_eps_(std::log(eps_)) {}
  void compute(const typename Base::Input& in, double, typename Base::Output& out) override {
    Vec v(joints());
    for (int i = 0; i < joints(); ++i)
      v[i] = command(in.q_d[i] - in.q[i], in.dq_d[i] - in.dq[i], in.qdd_d[i], mu1_[i], mu2_[i], k1_[i], k2_[i], r1_,
                     r2_, eps_, log_eps_, h_, out.s[i]);
    finish(in, v, out);
  }
  void tangent(const typename Base::Input& in, double, const GainsTangent& dg, const TangentN& dQ, const TangentN& dV,
               Vec& v, TangentN& dv) override {
    struct Shared {  // the one-number gains' Jets, the same on every joint: once per block
      Jet r1, r2, eps, log_eps, h;
    };
    std::array<Shared, law_detail::kMaxBlocks> shared;
    law_detail::joint_blocks(joints(), static_cast<int>(dQ.cols()), dv, [&](int i, int block, auto jet, auto store) {
      Shared& c = shared[static_cast<std::size_t>(block)];
      if (i == 0) {
        c.r1 = jet(r1_, dg[kMOverP]);
        c.r2 = jet(r2_, dg[kKOverL]);
        c.eps = jet(eps_, dg[kEps]);
        c.log_eps = log(c.eps);
        c.h = 1.0 / pow(jet(delta_, dg[kDelta]), jet(ab_, dg[kAlphaOverBeta]));
      }
      Jet s;
      const Jet vi = command(jet(in.q_d[i] - in.q[i], dQ, -1), jet(in.dq_d[i] - in.dq[i], dV, -1), in.qdd_d[i],
                             jet(mu1_[i], dg[kMu1]), jet(mu2_[i], dg[kMu2]), jet(k1_[i], dg[kK1]), jet(k2_[i], dg[kK2]),
                             c.r1, c.r2, c.eps, c.log_eps, c.h, s);
      v[i] = vi.a;
      store(vi, dv);
    });
  }

 private:
  using Jet = law_detail::Jet;
  // the gains' places in the descriptor (smc_ierl_law below)
  enum : int { kMu1, kMu2, kMOverP, kKOverL, kK1, kK2, kDelta, kAlphaOverBeta, kEps };
  /// v of one joint (eq. 28) and its s (eq. 4), on doubles or Jets; log_eps = log(eps), h = 1/Delta^(alpha/beta).
  template <class T>
  static T command(const T& e, const T& de, double qdd_d, const T& mu1, const T& mu2, const T& k1, const T& k2,
                   const T& r1, const T& r2, const T& eps, const T& log_eps, const T& h, T& s_out) {
    using std::abs, std::exp, std::log;
    const T a = abs(e);
    const double sg = law_detail::sign(e);
    // |e|^r as exp(r ln|e|): one logarithm serves both terms (pow is three times dearer)
    const T la = log(a), le = a > eps ? la : log_eps;
    const T p1 = a > 0 ? exp((r1 - 1.0) * la) : T(0.0);  // |e|^(r1-1), r1 > 1
    const T p2 = exp((r2 - 1.0) * le);                    // max(|e|, eps)^(r2-1)
    const T q2 = a > 0 ? exp(r2 * la) : T(0.0);         // |e|^r2
    const T s = de + mu1 * sg * p1 * a + mu2 * sg * q2;  // (4)
    s_out = s;
    // (28): qdd_d + d/dt of the surface's e-terms + reaching law (22)
    return qdd_d + (mu1 * r1 * p1 + mu2 * r2 * p2) * de + k1 * s + k2 * law_detail::sat(s, h);
  }
  Vec mu1_, mu2_, k1_, k2_;
  double r1_, r2_, eps_, delta_, ab_, h_, log_eps_;
};

void check(const Gains& g, const Where& at) {
  const double h = boundary_h(g);
  if (!std::isfinite(h) || !(h > 0))
    (at / "gains" / "Delta").fail("gives a boundary layer h = 1/Delta^(alpha/beta) out of range", g.scalar("Delta"));
}

}  // namespace

const LawDescriptor& smc_ierl_law() {
  using law_detail::kSampled;
  using law_detail::kSlowest;
  static const LawDescriptor law{
      "smc-ierl", "SMC-IERL", "#009e73",
      "the paper's eqs. (4), (22), (23), (28) and gains (mu1 = 1, mu2 = 3, m/p = 7/5, k/l = 5/7, K1 = 20, "
      "K2 = 2, Delta = 0.5, alpha/beta = 4); eps: ours",
      {gain_spec("mu1", 1, GainDomain::positive,
                "surface gain of sig(e)^(m/p) [rad^(1-m/p)/s]")
           .joint_wise()
           .log_bounds(0.1, 1000,
                        kSlowest,
                        kSampled)
           .tuned_by_default()
           .scales_with_period(1),
       gain_spec("mu2", 3, GainDomain::positive,
                "surface gain of sig(e)^(k/l) [rad^(1-k/l)/s]")
           .joint_wise()
           .log_bounds(0.1, 1000,
                        kSlowest,
                        kSampled)
           .tuned_by_default()
           .scales_with_period(1),
       gain_spec("m_over_p", 7.0 / 5.0, GainDomain::above_one,
                "exponent m/p of the fast term")
           .linear_bounds(1.05, 3,
                        "m/p -> 1 merges the term with the linear one: not distinguishable below 1.05",
                        "|e|^3 <= 1.25e-4 at the run's largest error (0.05 rad): the term vanishes")
           .tuned_by_default()
           .odd(),
       gain_spec("k_over_l", 5.0 / 7.0, GainDomain::unit_open,
                "exponent k/l of the terminal term")
           .linear_bounds(0.2, 0.95,
                        "|e|^0.2 is nearly sign(e) (0.55 at 0.05 rad, 0.25 at 1 mrad): a switching surface",
                        "k/l -> 1 merges the term with the linear one: not distinguishable above 0.95")
           .tuned_by_default()
           .odd(),
       gain_spec("K1", 20, GainDomain::positive,
                "reaching-law linear gain [1/s]")
           .joint_wise()
           .log_bounds(0.1, 1000,
                        kSlowest,
                        kSampled)
           .tuned_by_default()
           .scales_with_period(1),
       law_detail::switching_gain("K2", 2, "reaching-law saturated gain [rad/s^2]"),
       gain_spec("Delta", 0.5, GainDomain::positive,
                "boundary-layer parameter: phi = Delta^(alpha/beta) [rad/s]")
           .log_bounds(0.1, 1,
                        "phi = Delta^4 = 1e-4 rad/s (alpha/beta = 4): thinner than one sample's change of s, sat acts as sign",
                        "phi = Delta^4 = 1 rad/s: wider than the largest |s| of a run (0.37 rad/s), sat is linear everywhere")
           .tuned_by_default(),
       gain_spec("alpha_over_beta", 4, GainDomain::above_one,
                "boundary-layer exponent alpha/beta")
           .linear_bounds(1.05, 6,
                        "only h = 1/Delta^(alpha/beta) enters the law: not tuned by default (Delta is)",
                        "only h = 1/Delta^(alpha/beta) enters the law: not tuned by default (Delta is)"),
       gain_spec("eps", 1e-3, GainDomain::positive,
                "floor of |e| in the singular derivative term [rad]")
           .log_bounds(1e-5, 0.1,
                        "regularisation far below the run's errors",
                        "the regularisation reaches the run's errors")},
      &check,
      &law_detail::Makers<SmcIerl>::ur, &law_detail::Makers<SmcIerl>::chain};
  return law;
}

}  // namespace smctune
