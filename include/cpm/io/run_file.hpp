/// \file run_file.hpp
/// \brief OUT/run.h5: the probe time series and the run's metadata in one HDF5 file.
///
/// Layout: root attributes `format` ("cpm-petsc run 1"), `case`, `status`, `provenance` (JSON),
/// `summary` (JSON, as in summary.json), `resolved_case` (YAML); group /timeseries with one
/// float64 dataset per column of timeseries.csv (same names, full precision).
/// Rank 0 keeps the rows in memory and rewrites the file (temporary name, then rename) at every
/// checkpoint and at the end of the run; between those, timeseries.csv is the live record.
/// Not collective: call on rank 0 only.
#pragma once
#include <cpm/core/types.hpp>
#include <string>
#include <vector>

namespace cpm::io {

class RunFile {
public:
  void setup(const std::string &path, const std::vector<std::string> &columns)
  {
    m_path = path, m_columns = columns;
  }
  void append(const std::vector<double> &row) { m_rows.insert(m_rows.end(), row.begin(), row.end()); }
  std::size_t rows() const { return m_columns.empty() ? 0 : m_rows.size() / m_columns.size(); }
  /// \brief Continue a run: take the first n rows of an earlier run.h5 (false, with *why, if it
  /// lacks them or its columns differ).
  bool load(const std::string &earlier, std::size_t n, std::string *why);
  /// \brief Write the file with the given metadata; false if HDF5 failed.
  bool write(const std::string &case_name, const std::string &status, const std::string &provenance_json, const std::string &summary_json,
             const std::string &resolved_case) const;

private:
  std::string m_path;
  std::vector<std::string> m_columns;
  std::vector<double> m_rows; ///< row-major
};

} // namespace cpm::io
