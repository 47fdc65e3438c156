// The log as a MATLAB v5 .mat file (libmatio): one double column vector per log column.

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "slung/io/atomic_file.hpp"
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
  // matio writes a temporary; it is read back, synced and renamed into place only if whole
  const std::filesystem::path tmp = file.string() + ".tmp-" + std::to_string(::getpid());
  auto fail = [&](const char* what) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw WriteError(file.string() + ": " + what + " (" + std::strerror(errno ? errno : EIO) + ")");
  };
  errno = 0;
  mat_t* mat = Mat_CreateVer(tmp.c_str(), nullptr, MAT_FT_MAT5);
  if (mat == nullptr) fail("cannot create the .mat log");
  bool ok = true;
  for (std::size_t j = 0; j < m && ok; ++j) {
    std::size_t dims[2] = {n, 1};
    matvar_t* var = Mat_VarCreate(cols[j].name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                  data.data() + j * n, MAT_F_DONT_COPY_DATA);
    ok = var != nullptr && Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) == 0;
    if (var != nullptr) Mat_VarFree(var);
  }
  ok = Mat_Close(mat) == 0 && ok;
  if (!ok) fail("cannot write the .mat log");
  // read back: every column there, with all its samples
  mat_t* check = Mat_Open(tmp.c_str(), MAT_ACC_RDONLY);
  std::size_t found = 0;
  if (check != nullptr) {
    for (matvar_t* v; (v = Mat_VarReadNextInfo(check)) != nullptr; Mat_VarFree(v))
      if (v->rank == 2 && v->dims[0] == n) ++found;
    Mat_Close(check);
  }
  if (found != m) fail("the .mat log did not read back whole");
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  const bool synced = fd >= 0 && ::fsync(fd) == 0;
  if (fd >= 0) ::close(fd);
  if (!synced) fail("cannot sync the .mat log");
  if (std::rename(tmp.c_str(), file.c_str()) != 0) fail("cannot rename the .mat log into place");
  return true;
#else
  (void)file;
  (void)records;
  return false;
#endif
}

}  // namespace slung::io
