#include "smctune/fields.hpp"

#include <cmath>

namespace smctune {

using nlohmann::json;

void read_value(const json& v, const Where& at, double& out) {
  if (!v.is_number()) at.fail("must be a number", format_json(v));
  out = v.get<double>();
  if (!std::isfinite(out)) at.fail("must be finite", out);
}

void read_value(const json& v, const Where& at, bool& out) {
  if (!v.is_boolean()) at.fail("must be true or false", format_json(v));
  out = v.get<bool>();
}

void read_value(const json& v, const Where& at, std::string& out) {
  if (!v.is_string()) at.fail("must be a string", format_json(v));
  out = v.get<std::string>();
}

const json& read_array(const json& v, const Where& at, std::size_t size) {
  if (!v.is_array() || v.size() != size)
    at.fail("must be an array of " + std::to_string(size) + " elements",
            v.is_array() ? "an array of " + std::to_string(v.size()) : format_json(v));
  return v;
}

void read_value(const json& v, const Where& at, Mat3& out) {
  const json& rows = read_array(v, at, 3);
  for (std::size_t r = 0; r < 3; ++r) {
    if (!rows[r].is_array() || rows[r].size() != 3) at[r].fail("must be an array of 3 numbers", format_json(rows[r]));
    for (std::size_t c = 0; c < 3; ++c)
      read_value(rows[r][c], at[r][c], out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)));
  }
}

void read_value(const json& v, const Where& at, PerJoint<Vec6> out) {
  if (v.is_number()) {
    double x = 0;
    read_value(v, at, x);
    out.value.setConstant(x);
    return;
  }
  if (!v.is_array() || v.size() != static_cast<std::size_t>(kDof))
    at.fail("must be a number or an array of 6 numbers", format_json(v));
  read_value(v, at, out.value);
}

void read_value(const json& v, const Where& at, PerJoint<VecN> out) {
  if (v.is_number()) {
    double x = 0;
    read_value(v, at, x);
    out.value = VecN::Constant(1, x);
    return;
  }
  if (!v.is_array() || v.empty() || v.size() > static_cast<std::size_t>(kMaxJoints))
    at.fail("must be a number or an array of 1 to " + std::to_string(kMaxJoints) + " numbers", format_json(v));
  read_value(v, at, out.value);
}

VecN for_joints(const VecN& v, int joints, const Where& at) {
  if (v.size() == 1) return VecN::Constant(joints, v[0]);
  if (v.size() != joints)
    at.fail("has " + std::to_string(v.size()) + " values, the arm has " + std::to_string(joints) + " joints",
            format_values(v));
  return v;
}

long long read_integer(const json& v, const Where& at, long long lo, long long hi) {
  if (!v.is_number_integer()) at.fail("must be an integer", format_json(v));
  // an unsigned value above hi would wrap in get<long long>
  const bool fits = (!v.is_number_unsigned() || (hi >= 0 && v.get<std::uint64_t>() <= static_cast<std::uint64_t>(hi))) &&
                    v.get<long long>() >= lo && v.get<long long>() <= hi;
  if (!fits) at.fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", format_json(v));
  return v.get<long long>();
}

std::uint64_t read_unsigned(const json& v, const Where& at) {
  if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<long long>() < 0))
    at.fail("must be a non-negative integer (at most 2^64-1)", format_json(v));
  return v.get<std::uint64_t>();
}

FieldReader::FieldReader(const json& node, Where where, Presence presence)
    : node_(node), where_(std::move(where)), presence_(presence) {
  if (!node_.is_object()) where_.fail("must be an object", format_json(node_));
}

const json* FieldReader::find(const char* key, bool required_when_strict) {
  keys_.push_back(key);
  const auto it = node_.find(key);
  if (it != node_.end()) return &*it;
  if (required_when_strict && presence_ == Presence::required) (where_ / key).fail("is required", "nothing");
  return nullptr;
}

void FieldReader::finish() const {
  for (const auto& item : node_.items()) {
    bool listed = false;
    for (const char* k : keys_) listed = listed || item.key() == k;
    if (listed) continue;
    std::string allowed;
    for (const char* k : keys_) allowed += (allowed.empty() ? "" : ", ") + std::string(k);
    (where_ / item.key()).fail("unknown key (allowed: " + allowed + ")", format_json(item.value()));
  }
}

}  // namespace smctune
