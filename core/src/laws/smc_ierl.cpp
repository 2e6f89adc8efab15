// The paper's SMC-IERL, eqs. (4), (22), (23), (28): surface s = de + mu1 sig(e)^(m/p) + mu2 sig(e)^(k/l)
// with signed powers, reaching law ds = -K1 s - K2 sat(s) with sat(s) = sign(s) for |s| >= phi, h s
// inside, h = 1/Delta^(alpha/beta), phi = 1/h. The derivative term mu2 (k/l) |e|^(k/l - 1) de is
// singular at e = 0; |e| is floored at eps there (docs/CONTROL.md).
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
        r1_(g.scalar("m_over_p")), r2_(g.scalar("k_over_l")), eps_(g.scalar("eps")), h_(boundary_h(g)),
        log_eps_(std::log(eps_)) {}
  void compute(const typename Base::Input& in, double, typename Base::Output& out) override {
    const Vec e = in.q_d - in.q, de = in.dq_d - in.dq;
    Vec v(joints());
    for (int i = 0; i < joints(); ++i) {
      const double a = std::abs(e[i]), sg = law_detail::sign(e[i]);
      // |e|^r as exp(r ln|e|): one logarithm serves both terms (pow is three times dearer)
      const double la = std::log(a), le = a > eps_ ? la : log_eps_;
      const double p1 = a > 0 ? std::exp((r1_ - 1) * la) : 0.0;  // |e|^(r1-1), r1 > 1
      const double p2 = std::exp((r2_ - 1) * le);                 // max(|e|, eps)^(r2-1)
      const double q2 = a > 0 ? std::exp(r2_ * la) : 0.0;        // |e|^r2
      const double s = de[i] + mu1_[i] * sg * p1 * a + mu2_[i] * sg * q2;  // (4)
      out.s[i] = s;
      // (28): qdd_d + d/dt of the surface's e-terms + reaching law (22)
      v[i] = in.qdd_d[i] + (mu1_[i] * r1_ * p1 + mu2_[i] * r2_ * p2) * de[i] + k1_[i] * s +
             k2_[i] * reaching_sat(s, h_);
    }
    finish(in, v, out);
  }

 private:
  Vec mu1_, mu2_, k1_, k2_;
  double r1_, r2_, eps_, h_, log_eps_;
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
