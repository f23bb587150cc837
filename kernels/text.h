#pragma once
// The one whitespace folding of the project: a library's multi-line message
// made one line (fe/, app/) and scene names compared as deal.II compares them
// (app/scene.cc). In the lowest layer, beside the timer, because both layers
// need it.

#include <string>

namespace granbath
{
  /// \p s with every run of blanks (space, tab, CR, LF) made one space and no
  /// leading or trailing blank.
  inline std::string
  collapse_blanks(const std::string &s)
  {
    std::string out;
    for (const char c : s)
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n')
      {
        if (!out.empty() && out.back() != ' ')
          out += ' ';
      }
      else
        out += c;
    while (!out.empty() && out.back() == ' ')
      out.pop_back();
    return out;
  }
} // namespace granbath
