#pragma once
// Strict JSON parsing of user files (a syntax error, a repeated key, a number beyond double or a
// document nested too deep is an InputError naming the file and the field) and checked writing.
#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "smctune/types.hpp"
#include "smctune/where.hpp"

namespace smctune {

/// Values for error messages: "[1, 2, 3]" and "[[..], [..], [..]]" (10 significant digits).
std::string format_values(const Eigen::Ref<const Eigen::VectorXd>& v);
std::string format_matrix(const Eigen::Ref<const Eigen::MatrixXd>& m);

/// A vector as a JSON array of numbers, and a matrix as an array of rows.
nlohmann::json vec_json(const Eigen::Ref<const Eigen::VectorXd>& v);
nlohmann::json mat_json(const Eigen::Ref<const Eigen::MatrixXd>& m);

/// How deeply arrays and objects may nest in a user file. The deepest file the toolkit writes (a
/// Pareto result with its job) nests 7 levels; every recursive use of a parsed value (dump(),
/// equality, the readers) then stays far from the stack's limit.
inline constexpr std::size_t kMaxJsonDepth = 64;

/// Parses JSON text strictly: a syntax error, a number beyond double (1e309), a key repeated in
/// one object or arrays and objects nested more than kMaxJsonDepth levels is an InputError
/// "<file>:<line>:<column>: <field>: ..." naming the field (and, for a repeated key, both values;
/// for nesting, "<file>: <field>: ...").
nlohmann::json parse_json(const std::string& text, const std::string& file);
/// Reads (files.hpp: regular files only) and parses a file as parse_json does.
nlohmann::json read_json_file(const std::string& path);
/// Serialises a document that is written as output. nlohmann writes NaN and infinities as null;
/// here any non-finite number is an InputError naming `what` and the field instead, so no output
/// ever holds a null where a number belongs.
std::string dump_json(const nlohmann::json& doc, const std::string& what, int indent = 2);

}  // namespace smctune
