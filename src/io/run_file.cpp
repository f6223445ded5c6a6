/// \file run_file.cpp
/// \brief run.h5 with the sec2 driver from rank 0 (small, and written whole).
#include "h5_util.hpp"
#include <cpm/io/run_file.hpp>
#include <cstdio>

namespace cpm::io {

namespace {
constexpr const char *kFormat = "cpm-petsc run 1";

hid_t open_quiet(const std::string &path)
{
  H5E_auto2_t func;
  void *data;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  H5Eset_auto2(H5E_DEFAULT, func, data);
  return f;
}
} // namespace

bool RunFile::load(const std::string &earlier, std::size_t n, std::string *why)
{
  m_rows.clear();
  if (n == 0) return true;
  h5::Id f(open_quiet(earlier), H5Fclose);
  if (!f.ok()) return *why = "cannot open " + earlier, false;
  const std::size_t nc = m_columns.size();
  std::vector<std::vector<double>> cols(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    const std::string name = "timeseries/" + m_columns[c];
    if (H5Lexists(f, name.c_str(), H5P_DEFAULT) <= 0)
      return *why = earlier + " has no /" + name + ": the run was written by a cpm-petsc without that time-series column (see its summary.json " +
                    "\"version\"); continue it with that version, or start the case anew", false;
    if (h5::rows_of(f, name.c_str()) < (long long)n || !h5::read_rows(f, name.c_str(), H5T_NATIVE_DOUBLE, 1, 0, (long long)n, &cols[c]))
      return *why = earlier + " lacks the first " + std::to_string(n) + " rows of /" + name, false;
  }
  m_rows.resize(n * nc);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < nc; ++c) m_rows[r * nc + c] = cols[c][r];
  return true;
}

bool RunFile::write(const std::string &case_name, const std::string &status, const std::string &provenance_json, const std::string &summary_json,
                    const std::string &resolved_case) const
{
  const std::string tmp = m_path + ".tmp";
  const std::size_t nc = m_columns.size(), nr = rows();
  std::string why;
  const auto slash = m_path.find_last_of('/');
  if (!h5::room_for(slash == std::string::npos ? "." : m_path.substr(0, slash), 8.0 * nc * nr + 65536.0 + provenance_json.size() + summary_json.size() + resolved_case.size(), &why))
    return false;
  bool ok;
  {
    h5::Id f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    ok = f.ok() && h5::write_string_attr(f, "format", kFormat) && h5::write_string_attr(f, "case", case_name) && h5::write_string_attr(f, "status", status) &&
         h5::write_string_attr(f, "provenance", provenance_json) && h5::write_string_attr(f, "summary", summary_json) &&
         h5::write_string_attr(f, "resolved_case", resolved_case);
    h5::Id g(ok ? H5Gcreate2(f, "timeseries", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Gclose);
    ok = ok && g.ok();
    std::vector<double> col(nr);
    for (std::size_t c = 0; c < nc && ok; ++c) {
      for (std::size_t r = 0; r < nr; ++r) col[r] = m_rows[r * nc + c];
      const hsize_t dims[1] = {(hsize_t)nr};
      h5::Id space(H5Screate_simple(1, dims, nullptr), H5Sclose);
      h5::Id d(space.ok() ? H5Dcreate2(g, m_columns[c].c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Dclose);
      ok = d.ok() && (nr == 0 || H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, col.data()) >= 0);
    }
  }
  return ok && std::rename(tmp.c_str(), m_path.c_str()) == 0;
}

} // namespace cpm::io
