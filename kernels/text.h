#pragma once
// The one whitespace folding of the project: a library's multi-line message
// made one line (solver/, app/) and scene names compared as deal.II compares them
// (app/scene.cc); and the escaping that keeps a message echoing a scene's bytes
// one printable line; the edit distance behind every "did you mean" (an
// Expectations quantity, a swept entry). In the lowest layer, beside the
// timer, because both layers need it.

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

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

  /// Levenshtein distance between \p a and \p b (insertions, deletions and
  /// substitutions of one character), letters compared without case if
  /// \p ignore_case.
  inline std::size_t
  edit_distance(const std::string &a,
                const std::string &b,
                const bool         ignore_case = false)
  {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j)
      row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
    {
      std::size_t diagonal = row[0];
      row[0]               = i;
      for (std::size_t j = 1; j <= b.size(); ++j)
      {
        const std::size_t up   = row[j];
        const bool        same = ignore_case
                                     ? std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                                    std::tolower(static_cast<unsigned char>(b[j - 1]))
                                     : a[i - 1] == b[j - 1];
        row[j]   = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
        diagonal = up;
      }
    }
    return row[b.size()];
  }

  /// The "did you mean" of a misspelt name: the first of \p candidates
  /// nearest to \p word in edit_distance(), if it is at most \p max_distance
  /// away; empty otherwise.
  inline std::string
  closest_match(const std::vector<std::string> &candidates,
                const std::string              &word,
                const std::size_t               max_distance,
                const bool                      ignore_case = false)
  {
    std::string best;
    std::size_t best_distance = max_distance + 1;
    for (const auto &c : candidates)
      if (const auto d = edit_distance(c, word, ignore_case); d < best_distance)
      {
        best          = c;
        best_distance = d;
      }
    return best;
  }
} // namespace granbath
