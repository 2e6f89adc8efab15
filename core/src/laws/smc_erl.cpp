// SMC with the exponential reaching law, the paper's eq. (34) with qdd_d where it prints dq_d:
// s = K3 e + de, v = qdd_d + K3 de + K1 s + K2 sign(s).
#include "model_based.hpp"
#include "rate_bounds.hpp"

namespace smctune {
namespace {

template <class Arm>
class SmcErl final : public law_detail::ModelBasedController<Arm> {
  using Base = law_detail::ModelBasedController<Arm>;
  using typename Base::Vec;
  using Base::finish;
  using Base::gain;
  using Base::joints;

 public:
  SmcErl(const typename Arm::Model& model, const Gains& g)
      : Base(model), k3_(gain(g, "K3")), k1_(gain(g, "K1")), k2_(gain(g, "K2")) {}
  void compute(const typename Base::Input& in, double, typename Base::Output& out) override {
    Vec v(joints());
    for (int i = 0; i < joints(); ++i)
      v[i] = command(in.q_d[i] - in.q[i], in.dq_d[i] - in.dq[i], in.qdd_d[i], k3_[i], k1_[i], k2_[i], out.s[i]);
    finish(in, v, out);
  }
  void tangent(const typename Base::Input& in, double, const GainsTangent& dg, const TangentN& dQ, const TangentN& dV,
               Vec& v, TangentN& dv) override {
    law_detail::joint_blocks(joints(), static_cast<int>(dQ.cols()), dv, [&](int i, int, auto jet, auto store) {
      Jet s;
      const Jet vi = command(jet(in.q_d[i] - in.q[i], dQ, -1), jet(in.dq_d[i] - in.dq[i], dV, -1), in.qdd_d[i],
                             jet(k3_[i], dg[0]), jet(k1_[i], dg[1]), jet(k2_[i], dg[2]), s);
      v[i] = vi.a;
      store(vi, dv);
    });
  }

 private:
  using Jet = law_detail::Jet;
  /// v of one joint (eq. 34) and its s, on doubles or Jets.
  template <class T>
  static T command(const T& e, const T& de, double qdd_d, const T& k3, const T& k1, const T& k2, T& s_out) {
    const T s = k3 * e + de;
    s_out = s;
    return qdd_d + k3 * de + k1 * s + k2 * law_detail::sign(s);
  }
  Vec k3_, k1_, k2_;  // the descriptor's gains 0, 1, 2
};

}  // namespace

const LawDescriptor& smc_erl_law() {
  static const LawDescriptor law{
      "smc-erl", "SMC-ERL", "#d55e00", "the paper's eq. (34) and gains K3 = 5, K1 = 20, K2 = 2",
      {law_detail::rate_gain("K3", 5, "sliding-surface slope [1/s]"),
       law_detail::rate_gain("K1", 20, "reaching-law linear gain [1/s]"),
       law_detail::switching_gain("K2", 2, "reaching-law switching gain [rad/s^2]")},
      nullptr,
      &law_detail::Makers<SmcErl>::ur, &law_detail::Makers<SmcErl>::chain};
  return law;
}

}  // namespace smctune
