#pragma once
// The one whitespace folding of the project: a library's multi-line message
// made one line (solver/, app/) and scene names compared as deal.II compares them
// (app/scene.cc); and the escaping that keeps a message echoing a scene's bytes
// one printable line. In the lowest layer, beside the timer, because both
// layers need it.

#include <string>

namespace granbath
{
  /// \p s without leading and trailing \p blanks.
  inline std::string
  trim(const std::string &s, const char *blanks = " \t")
  {
    const auto first = s.find_first_not_of(blanks);
    if (first == std::string::npos)
      return "";
    return s.substr(first, s.find_last_not_of(blanks) - first + 1);
  }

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

  /// \p s with what a terminal would not print as one line escaped as \xNN:
  /// control bytes (C0, DEL), C1 controls written in UTF-8 (U+0080..U+009F,
  /// e.g. NEL) and bytes that are not valid UTF-8. An error message that
  /// echoes a garbage line of a scene stays one readable line.
  inline std::string
  printable(const std::string &s)
  {
    static const char hex[] = "0123456789abcdef";
    std::string       out;
    const auto        escape = [&](const unsigned char c)
    {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    };
    const auto continuation = [&](const std::size_t i)
    { return i < s.size() && (static_cast<unsigned char>(s[i]) & 0xc0) == 0x80; };
    for (std::size_t i = 0; i < s.size();)
    {
      const auto c = static_cast<unsigned char>(s[i]);
      if (c < 0x80)
      {
        if (c < 0x20 || c == 0x7f)
          escape(c);
        else
          out += static_cast<char>(c);
        ++i;
        continue;
      }
      // Length of a well-formed UTF-8 sequence starting with c (0: invalid).
      const std::size_t n     = c >= 0xc2 && c <= 0xdf   ? 2
                                : c >= 0xe0 && c <= 0xef ? 3
                                : c >= 0xf0 && c <= 0xf4 ? 4
                                                         : 0;
      bool              valid = n > 0;
      for (std::size_t k = 1; valid && k < n; ++k)
        valid = continuation(i + k);
      const bool c1 =
          n == 2 && valid && c == 0xc2 && static_cast<unsigned char>(s[i + 1]) < 0xa0;
      if (!valid || c1)
      {
        escape(c);
        ++i;
        continue;
      }
      out.append(s, i, n);
      i += n;
    }
    return out;
  }
} // namespace granbath
