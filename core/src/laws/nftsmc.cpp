// Nonsingular fast terminal sliding-mode control (Yang and Yang 2011, Int. J. Robust Nonlinear
// Control 21(16); the nonsingular terminal surface after Feng, Yu and Man 2002, Automatica 38(12)),
// per joint: s = e + alpha sig(e)^lambda1 + beta sig(de)^lambda2 with 1 < lambda2 < 2, lambda1 > lambda2, and
//   v = qdd_d + sig(de)^(2 - lambda2) (1 + alpha lambda1 |e|^(lambda1 - 1)) / (beta lambda2) + K1 s + K2 sign(s),
// which gives ds/dt = -beta lambda2 |de|^(lambda2 - 1) (K1 s + K2 sign(s)) on an exact model: no
// division by |de| (nonsingular), finite-time reaching and a fast terminal surface.
#include "model_based.hpp"
#include "rate_bounds.hpp"

#include "smctune/json_io.hpp"

namespace smctune {
namespace {

template <class Arm>
class Nftsmc final : public law_detail::ModelBasedController<Arm> {
  using Base = law_detail::ModelBasedController<Arm>;
  using typename Base::Vec;
  using Base::finish;
  using Base::gain;
  using Base::joints;

 public:
  Nftsmc(const typename Arm::Model& model, const Gains& g)
      : Base(model), alpha_(gain(g, "alpha")), beta_(gain(g, "beta")), k1_(gain(g, "K1")),
        k2_(gain(g, "K2")), l1_(g.scalar("lambda1")), l2_(g.scalar("lambda2")) {}
  void compute(const typename Base::Input& in, double, typename Base::Output& out) override {
    const Vec e = in.q_d - in.q, de = in.dq_d - in.dq;
    Vec v(joints());
    for (int i = 0; i < joints(); ++i) {
      const double ae = std::abs(e[i]), ad = std::abs(de[i]);
      const double s = e[i] + alpha_[i] * signed_power(e[i], l1_) + beta_[i] * signed_power(de[i], l2_);
      out.s[i] = s;
      const double equivalent = (ad > 0 ? law_detail::sign(de[i]) * std::pow(ad, 2 - l2_) : 0.0) *
                                (1 + alpha_[i] * l1_ * std::pow(ae, l1_ - 1)) / (beta_[i] * l2_);
      v[i] = in.qdd_d[i] + equivalent + k1_[i] * s + k2_[i] * law_detail::sign(s);
    }
    finish(in, v, out);
  }

 private:
  Vec alpha_, beta_, k1_, k2_;
  double l1_, l2_;
};

void check(const Gains& g, const Where& at) {
  if (!(g.scalar("lambda1") > g.scalar("lambda2")))
    (at / "gains" / "lambda1").fail("must be above lambda2 (" + format_value(g.scalar("lambda2")) + ")", g.scalar("lambda1"));
}

}  // namespace

const LawDescriptor& nftsmc_law() {
  static const LawDescriptor law{
      "nftsmc", "NFTSMC", "#e69f00",
      "nonsingular fast terminal SMC (Yang and Yang 2011; Feng, Yu and Man 2002); defaults ours: alpha = 1, "
      "lambda1 = 2, beta = 0.1, lambda2 = 5/3 (Feng et al.'s p/q), K1 = 20, K2 = 2 (the paper's reaching gains)",
      {gain_spec("alpha", 1, GainDomain::positive,
                "surface gain of sig(e)^lambda1 [rad^(1-lambda1)]")
           .joint_wise()
           .log_bounds(0.01, 100,
                        "alpha |e|^2 = 2.5e-5 rad at 0.05 rad: the fast term vanishes",
                        "alpha |e|^2 = 0.25 rad at 0.05 rad: five times the linear term, which it then replaces")
           .tuned_by_default(),
       gain_spec("lambda1", 2, GainDomain::above_one,
                "exponent of the fast term")
           .linear_bounds(2, 3,
                        "kept above lambda2's range (the law needs lambda1 > lambda2)",
                        "|e|^3 <= 1.25e-4 at the run's largest error (0.05 rad): the term vanishes")
           .tuned_by_default(),
       gain_spec("beta", 0.1, GainDomain::positive,
                "surface gain of sig(de)^lambda2 [s^lambda2 rad^(1-lambda2)]")
           .joint_wise()
           .log_bounds(1e-3, 10,
                        "on the surface |de| = (|e|/beta)^(1/lambda2) = 50 rad/s at 0.05 rad: beyond the speed bound",
                        "on the surface |de| = 0.04 rad/s at 0.05 rad: slower than the path itself")
           .tuned_by_default(),
       gain_spec("lambda2", 5.0 / 3.0, GainDomain::one_to_two,
                "exponent p/q of the terminal derivative term")
           .linear_bounds(1.05, 1.95,
                        "the nonsingular surface needs 1 < p/q: 0.05 from the singular end",
                        "and p/q < 2: 0.05 from the end where the equivalent control loses its continuity")
           .tuned_by_default()
           .odd(),
       law_detail::rate_gain("K1", 20, "reaching-law linear gain [1/s]"),
       law_detail::switching_gain("K2", 2, "reaching-law switching gain [rad/s^2]")},
      &check,
      &law_detail::Makers<Nftsmc>::ur, &law_detail::Makers<Nftsmc>::chain};
  return law;
}

}  // namespace smctune
