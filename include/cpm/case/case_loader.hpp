/// \file case_loader.hpp
/// \brief Strict YAML case loading: parse, apply `-set key.path=value` overrides, validate, fill defaults.
///
/// Pure C++ with no PETSc or MPI calls, so it can be unit-tested and fuzzed on its own. The app
/// layer reads the file on rank 0, broadcasts the text and calls load_case_text() on every rank.
/// Errors are collected (all of them, not only the first) as "FILE: key.path: problem (allowed: ...)".
#pragma once

#include <cpm/case/case_spec.hpp>
#include <string>
#include <vector>

namespace cpm::casefile {

struct LoadResult {
  bool ok = false;
  std::vector<std::string> errors; ///< each names the file and the key path
  CaseSpec spec;                   ///< valid only when ok
  std::string resolved_yaml;       ///< the case with every default filled in (valid only when ok)
};

/// \brief Read a file's bytes. Fails (ok=false, message in *error) if unreadable, empty or not UTF-8.
/// Not collective.
bool read_case_file(const std::string &path, std::string *text, std::string *error);

/// \brief Parse and validate case text. `file_name` is used in messages only.
/// `overrides` are "key.path=value" strings; list elements are addressed by index ("probes.0.x=1").
/// The value is parsed as YAML (so "[1, 2]" is a sequence). Overriding a key that is not in the
/// schema is an error like an unknown key in the file. Not collective.
LoadResult load_case_text(const std::string &yaml_text, const std::string &file_name, const std::vector<std::string> &overrides);

/// \brief The resolved case as YAML (every key, defaults included). Loading it gives back an equal CaseSpec.
std::string to_yaml(const CaseSpec &spec);

} // namespace cpm::casefile
