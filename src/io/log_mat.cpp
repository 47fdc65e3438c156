// The log as a MATLAB v5 .mat file (libmatio): one double column vector per log column.

#include <string>

#include "slung/io/log_csv.hpp"
#include "slung/io/run_job.hpp"

#ifdef SLUNG_HAVE_MATIO
#include <matio.h>
#endif

namespace slung::io {

bool mat_export_available() {
#ifdef SLUNG_HAVE_MATIO
  return true;
#else
  return false;
#endif
}

bool write_mat_log(const std::filesystem::path& file, const std::vector<StepRecord>& records) {
#ifdef SLUNG_HAVE_MATIO
  const auto& cols = log_columns();
  const std::size_t n = records.size(), m = cols.size();
  // row-major values -> one contiguous column per signal
  std::vector<double> row, data(n * m);
  for (std::size_t i = 0; i < n; ++i) {
    row.clear();
    log_values(records[i], row);
    for (std::size_t j = 0; j < m; ++j) data[j * n + i] = row[j];
  }
  mat_t* mat = Mat_CreateVer(file.c_str(), nullptr, MAT_FT_MAT5);
  if (mat == nullptr) throw OutputError(file.string() + ": cannot write the .mat log");
  bool ok = true;
  for (std::size_t j = 0; j < m && ok; ++j) {
    std::size_t dims[2] = {n, 1};
    matvar_t* var = Mat_VarCreate(cols[j].name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                  data.data() + j * n, MAT_F_DONT_COPY_DATA);
    ok = var != nullptr && Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) == 0;
    if (var != nullptr) Mat_VarFree(var);
  }
  Mat_Close(mat);
  if (!ok) throw OutputError(file.string() + ": cannot write the .mat log");
  return true;
#else
  (void)file;
  (void)records;
  return false;
#endif
}

}  // namespace slung::io
