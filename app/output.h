#pragma once
// Output files are written whole: to NAME.tmp in the same directory, then
// renamed over NAME (atomic on POSIX), so a crash or a bad run never leaves a
// half-written file and never clobbers a previous good one.

#include <string>

namespace granbath
{
  /// Create \p directory (and parents) and check that it is writable; throws a
  /// user-facing dealii::ExcMessage naming \p parameter otherwise.
  void
  prepare_output_directory(const std::string &directory, const std::string &parameter);

  /// Write \p content to \p path atomically.
  void
  write_file_atomically(const std::string &path, const std::string &content);
} // namespace granbath
