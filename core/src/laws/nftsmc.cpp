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
    Vec v(joints());
    for (int i = 0; i < joints(); ++i)
      v[i] = command(in.q_d[i] - in.q[i], in.dq_d[i] - in.dq[i], in.qdd_d[i], alpha_[i], beta_[i], k1_[i], k2_[i], l1_,
                     l2_, out.s[i]);
    finish(in, v, out);
  }
  void tangent(const typename Base::Input& in, double, const GainsTangent& dg, const TangentN& dQ, const TangentN& dV,
               Vec& v, TangentN& dv) override {
    law_detail::joint_blocks(joints(), static_cast<int>(dQ.cols()), dv, [&](int i, int, auto jet, auto store) {
      Jet s;
      const Jet vi = command(jet(in.q_d[i] - in.q[i], dQ, -1), jet(in.dq_d[i] - in.dq[i], dV, -1), in.qdd_d[i],
                             jet(alpha_[i], dg[0]), jet(beta_[i], dg[2]), jet(k1_[i], dg[4]), jet(k2_[i], dg[5]),
                             jet(l1_, dg[1]), jet(l2_, dg[3]), s);
      v[i] = vi.a;
      store(vi, dv);
    });
  }

 private:
  using Jet = law_detail::Jet;
  /// v of one joint and its s, on doubles or Jets (|x|^r at x = 0: value 0, derivative taken as 0).
  template <class T>
  static T command(const T& e, const T& de, double qdd_d, const T& alpha, const T& beta, const T& k1, const T& k2,
                   const T& l1, const T& l2, T& s_out) {
    using std::abs, std::pow;
    const T ae = abs(e), ad = abs(de);
    const T s = e + alpha * law_detail::spow(e, l1) + beta * law_detail::spow(de, l2);
    s_out = s;
    const T equivalent = (ad > 0 ? law_detail::sign(de) * pow(ad, 2.0 - l2) : T(0.0)) *
                         (1.0 + alpha * l1 * (ae > 0 ? pow(ae, l1 - 1.0) : T(0.0))) / (beta * l2);
    return qdd_d + equivalent + k1 * s + k2 * law_detail::sign(s);
  }
  Vec alpha_, beta_, k1_, k2_;  // the descriptor's gains 0, 2, 4, 5
  double l1_, l2_;              // 1, 3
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
