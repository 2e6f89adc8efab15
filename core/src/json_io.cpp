#include "smctune/json_io.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include "smctune/files.hpp"

namespace smctune {

using nlohmann::json;

std::string format_values(const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::ostringstream os;
  os.precision(10);
  os << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
  os << ']';
  return os.str();
}

std::string format_matrix(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) s += (r ? ", " : "") + format_values(m.row(r).transpose());
  return s + "]";
}

json vec_json(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

json mat_json(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vec_json(m.row(r).transpose()));
  return rows;
}

namespace {

/// Builds the document from nlohmann's SAX events (nlohmann's own parser does the lexing), keeping
/// the path of the value being read for messages, and rejecting a key repeated in one object
/// (nlohmann would keep the last value silently).
class StrictBuilder final : public json::json_sax_t {
 public:
  StrictBuilder(const std::string& text, const std::string& file) : text_(text), file_(file) {}
  json result;

  bool null() override { return add(json(nullptr)); }
  bool boolean(bool v) override { return add(json(v)); }
  bool number_integer(number_integer_t v) override { return add(json(v)); }
  bool number_unsigned(number_unsigned_t v) override { return add(json(v)); }
  bool number_float(number_float_t v, const string_t&) override { return add(json(v)); }
  bool string(string_t& v) override { return add(json(v)); }
  bool binary(binary_t&) override { return add(json()); }  // never produced by JSON text
  bool start_object(std::size_t) override {
    check_depth();
    json* p = insert(json::object());
    frames_.push_back({p, std::string(), false});
    return true;
  }
  bool key(string_t& k) override {
    Frame& f = frames_.back();
    if (f.node->contains(k)) {
      pending_ = Duplicate{frames_.size(), path() + (path().empty() ? "" : ".") + k,
                           format_json(f.node->at(k))};
    }
    f.key = k;
    f.has_key = true;
    return true;
  }
  bool end_object() override { return end_container(); }
  bool start_array(std::size_t) override {
    check_depth();
    json* p = insert(json::array());
    frames_.push_back({p, std::string(), false});
    return true;
  }
  bool end_array() override { return end_container(); }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& ex) override {
    std::string what = ex.what();
    if (const auto close = what.find("] "); what.rfind("[json.exception.", 0) == 0 && close != std::string::npos)
      what = what.substr(close + 2);
    if (ex.id == 406) what = "number out of the range of a double: " + what;
    const std::string field = path_in_progress();
    throw InputError(file_ + ":" + location(position) + ": " + (field.empty() ? "" : field + ": ") +
                     "invalid JSON: " + what);
  }

 private:
  struct Frame {
    json* node;
    std::string key;
    bool has_key;
  };
  struct Duplicate {
    std::size_t depth;  // frames_.size() when the key was read
    std::string field, first;
  };

  /// Before a container opens: kMaxJsonDepth levels at most (a deeper value would overflow the
  /// stack of every recursive use of the document, the error message's own formatting included).
  void check_depth() const {
    if (frames_.size() < kMaxJsonDepth) return;
    std::string field = path_in_progress();
    if (field.size() > 80) field = field.substr(0, 77) + "...";
    throw InputError(file_ + ": " + (field.empty() ? "(top level)" : field) +
                     ": arrays and objects nested more than " + std::to_string(kMaxJsonDepth) +
                     " levels deep (got a deeper value)");
  }

  std::string location(std::size_t position) const {
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i < std::min(position, text_.size()); ++i) {
      if (text_[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    return std::to_string(line) + ":" + std::to_string(column);
  }

  /// Path of the innermost container's child in progress ("links[2].mass").
  std::string path(std::size_t frames) const {
    std::string p;
    for (std::size_t i = 0; i < frames; ++i) {
      const Frame& f = frames_[i];
      const bool last = i + 1 == frames_.size();  // the innermost container
      if (f.node->is_object()) {
        if (f.has_key) p += (p.empty() ? "" : ".") + f.key;
      } else {
        // a finished child is counted in size(); the one in progress is the next index
        const std::size_t n = f.node->size();
        p += "[" + std::to_string(last ? n : (n ? n - 1 : 0)) + "]";
      }
    }
    return p;
  }
  std::string path() const { return frames_.empty() ? "" : path(frames_.size() - 1); }
  std::string path_in_progress() const { return path(frames_.size()); }

  json* insert(json&& v) {
    if (frames_.empty()) {
      result = std::move(v);
      return &result;
    }
    Frame& f = frames_.back();
    if (f.node->is_array()) {
      f.node->push_back(std::move(v));
      return &f.node->back();
    }
    json& slot = (*f.node)[f.key];
    slot = std::move(v);
    return &slot;
  }
  bool add(json&& v) {
    insert(std::move(v));
    check_duplicate();
    return true;
  }
  bool end_container() {
    frames_.pop_back();
    check_duplicate();
    return true;
  }
  /// After the value of a repeated key is complete: the error, with both values.
  void check_duplicate() {
    if (!pending_ || pending_->depth != frames_.size()) return;
    const Frame& f = frames_.back();
    throw InputError(file_ + ": " + pending_->field + ": key given twice in one object (first " +
                     pending_->first + ", then " + format_json(f.node->at(f.key)) + ")");
  }

  const std::string& text_;
  const std::string& file_;
  std::vector<Frame> frames_;
  std::optional<Duplicate> pending_;
};

void check_finite(const json& v, const std::string& what, const std::string& field) {
  if (v.is_number_float() && !std::isfinite(v.get<double>()))
    throw InputError(what + ": " + (field.empty() ? "(top level)" : field) +
                     ": the result is not finite (an input is out of range)");
  if (v.is_object())
    for (const auto& item : v.items()) check_finite(item.value(), what, field + (field.empty() ? "" : ".") + item.key());
  if (v.is_array())
    for (std::size_t i = 0; i < v.size(); ++i) check_finite(v[i], what, field + "[" + std::to_string(i) + "]");
}

}  // namespace

json parse_json(const std::string& text, const std::string& file) {
  StrictBuilder builder(text, file);
  json::sax_parse(text, &builder);
  return std::move(builder.result);
}

json read_json_file(const std::string& path) { return parse_json(read_text_file(path), path); }

std::string dump_json(const json& doc, const std::string& what, int indent) {
  check_finite(doc, what, "");
  return doc.dump(indent);
}

}  // namespace smctune
