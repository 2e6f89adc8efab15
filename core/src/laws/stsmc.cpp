// Super-twisting sliding-mode control (second-order SMC; Levant 1993, Int. J. Control 58(6);
// Lyapunov analysis and gain conditions: Moreno and Osorio 2012, IEEE TAC 57(4)), on the linear
// surface s = de + lambda e per joint. With the model's M, C dq + G the sliding dynamics are the
// super-twisting algorithm
//   ds/dt = -k1 |s|^(1/2) sign(s) + w,  dw/dt = -k2 sign(s),
// i.e. v = qdd_d + lambda de + k1 sig(s)^(1/2) + z with z = -w, z_{k+1} = z_k + dt k2 sign(s_k)
// (the integral, a rectangle sum of the samples before, like CTC's). A continuous control that
// reaches s = ds = 0 in finite time against perturbations with a bounded derivative L when k1 and
// k2 are large enough (about k1 >= 9.2 sqrt(L) at k2 = 1.1 L); the defaults k1 = 1.5 sqrt(L),
// k2 = 1.1 L are Levant's pairing for his differentiator, not that condition (docs/CONTROL.md).
#include "model_based.hpp"
#include "rate_bounds.hpp"

namespace smctune {
namespace {

template <class Arm>
class Stsmc final : public law_detail::ModelBasedController<Arm> {
  using Base = law_detail::ModelBasedController<Arm>;
  using typename Base::Vec;
  using Base::finish;
  using Base::gain;
  using Base::joints;

 public:
  Stsmc(const typename Arm::Model& model, const Gains& g)
      : Base(model), lambda_(gain(g, "lambda")), k1_(gain(g, "k1")), k2_(gain(g, "k2")) {}
  void reset() override {
    z_.setZero();
    d_z_.resize(joints(), 0);
  }
  void compute(const typename Base::Input& in, double dt, typename Base::Output& out) override {
    Vec v(joints());
    for (int i = 0; i < joints(); ++i)
      v[i] = command(in.q_d[i] - in.q[i], in.dq_d[i] - in.dq[i], in.qdd_d[i], lambda_[i], k1_[i], k2_[i], dt, z_[i],
                     out.s[i]);
    finish(in, v, out);
  }
  void tangent(const typename Base::Input& in, double dt, const GainsTangent& dg, const TangentN& dQ, const TangentN& dV,
               Vec& v, TangentN& dv) override {
    const int p = static_cast<int>(dQ.cols());
    if (d_z_.cols() != p) d_z_.setZero(joints(), p);
    law_detail::joint_blocks(joints(), p, dv, [&](int i, int, auto jet, auto store) {
      Jet s, z = jet(z_[i], d_z_);
      const Jet vi = command(jet(in.q_d[i] - in.q[i], dQ, -1), jet(in.dq_d[i] - in.dq[i], dV, -1), in.qdd_d[i],
                             jet(lambda_[i], dg[0]), jet(k1_[i], dg[1]), jet(k2_[i], dg[2]), dt, z, s);
      v[i] = vi.a;
      store(vi, dv);
      store(z, d_z_);
    });
  }

 private:
  using Jet = law_detail::Jet;
  /// v of one joint and its s, on doubles or Jets; advances the integral z.
  template <class T>
  static T command(const T& e, const T& de, double qdd_d, const T& lambda, const T& k1, const T& k2, double dt, T& z,
                   T& s_out) {
    const T s = de + lambda * e;
    s_out = s;
    const T v = qdd_d + lambda * de + k1 * law_detail::sqrt_abs(s) * law_detail::sign(s) + z;
    z += dt * k2 * law_detail::sign(s);
    return v;
  }
  Vec lambda_, k1_, k2_;  // the descriptor's gains 0, 1, 2
  Vec z_ = Base::zeros();
  TangentN d_z_;  // z's tangent
};

}  // namespace

const LawDescriptor& stsmc_law() {
  static const LawDescriptor law{
      "stsmc", "ST-SMC", "#cc79a7",
      "super-twisting (Levant 1993; Moreno and Osorio 2012); defaults ours: lambda = 5 as SMC-ERL's K3, "
      "k1 = 1.5 sqrt(L) = 15, k2 = 1.1 L = 110 for L = 100 rad/s^3 (the differentiator's pairing: no guarantee "
      "for the controller, which asks for about k1 >= 9.2 sqrt(L) at k2 = 1.1 L)",
      {law_detail::rate_gain("lambda", 5, "sliding-surface slope [1/s]"),
       gain_spec("k1", 15, GainDomain::positive,
                "super-twisting proportional gain [rad^(1/2)/s^(3/2)]")
           .joint_wise()
           .log_bounds(0.1, 1000,
                        "k1 |s|^(1/2) below 0.01 rad/s^2 at |s| = 0.01 rad/s: no effect",
                        "k1 |s|^(1/2) = 224 rad/s^2 at |s| = 0.05 rad/s: the term alone saturates joint 2 (180 rad/s^2)")
           .tuned_by_default(),
       gain_spec("k2", 110, GainDomain::positive,
                "super-twisting integral gain [rad/s^3]")
           .joint_wise()
           .log_bounds(0.1, 1e5,
                        "k2 T = 1 rad/s^2 over the whole 10 s run: the integral has no effect",
                        "k2 dt = 100 rad/s^2 per 1 ms sample: the integral crosses joint 2's whole authority in two samples")
           .tuned_by_default()
           .scales_with_period(1)},
      nullptr,
      &law_detail::Makers<Stsmc>::ur, &law_detail::Makers<Stsmc>::chain};
  return law;
}

}  // namespace smctune
