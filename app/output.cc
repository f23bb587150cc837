#include "output.h"

#include <deal.II/base/exceptions.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace granbath
{
  void
  prepare_output_directory(const std::string &directory, const std::string &parameter)
  {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(directory, ec);
    AssertThrow(!ec && fs::is_directory(directory),
                dealii::ExcMessage(parameter + " = '" + directory +
                                   "' cannot be created (" + ec.message() +
                                   "). Choose a writable directory."));
    const fs::path probe = fs::path(directory) / ".granbath-write-probe";
    {
      std::ofstream out(probe);
      AssertThrow(
          out.good(),
          dealii::ExcMessage(parameter + " = '" + directory +
                             "' is not writable. Choose a writable directory."));
    }
    fs::remove(probe, ec);
  }

  void
  write_file_atomically(const std::string &path, const std::string &content)
  {
    const std::string tmp = path + ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary);
      out << content;
      out.close();
      AssertThrow(out.good(), dealii::ExcMessage("could not write '" + tmp + "'"));
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    AssertThrow(!ec,
                dealii::ExcMessage("could not rename '" + tmp + "' to '" + path +
                                   "': " + ec.message()));
  }
} // namespace granbath
