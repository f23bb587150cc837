#include "prm_text.h"

#include <kernels/text.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

namespace granbath
{
  namespace
  {
    /// Whether \p text (blanks collapsed) starts with keyword \p word in lower
    /// or upper case, as deal.II accepts, followed by a blank or the end; the
    /// rest, blanks collapsed, goes to \p rest.
    bool
    keyword(const std::string &text, const std::string &word, std::string &rest)
    {
      std::string upper = word;
      std::transform(upper.begin(), upper.end(), upper.begin(), ::toupper);
      if (text.compare(0, word.size(), word) != 0 &&
          text.compare(0, upper.size(), upper) != 0)
        return false;
      if (text.size() > word.size() && text[word.size()] != ' ')
        return false;
      rest = collapse_blanks(text.substr(word.size()));
      return true;
    }

    /// What the logical line \p logical (its characters at \p offsets of the
    /// file) says; \p path is the subsection path before it and after it.
    PrmStatement
    classify(const std::string              &logical,
             const std::vector<std::size_t> &offsets,
             std::vector<std::string>       &path)
    {
      PrmStatement      s;
      const std::string text = collapse_blanks(logical);
      s.path                 = path;
      std::string rest;
      if (keyword(text, "subsection", rest))
      {
        s.kind = PrmStatement::Kind::subsection;
        s.name = rest;
        path.push_back(rest);
      }
      else if (keyword(text, "end", rest) && rest.empty())
      {
        s.kind = PrmStatement::Kind::end;
        if (!path.empty())
          path.pop_back();
      }
      else if (keyword(text, "set", rest))
      {
        s.kind = PrmStatement::Kind::set;
        s.name = collapse_blanks(rest.substr(0, rest.find('=')));
        // The keyword holds no '=': the line's first is the entry's.
        const auto eq = logical.find('=');
        if (eq != std::string::npos)
        {
          s.has_value = true;
          s.value     = logical.substr(eq + 1);
          s.value_offsets.assign(offsets.begin() + eq + 1, offsets.end());
        }
      }
      else if (keyword(text, "include", rest) && !rest.empty())
      {
        s.kind = PrmStatement::Kind::include;
        s.name = rest;
      }
      return s;
    }
  } // namespace

  std::vector<PrmStatement>
  prm_statements(const std::string &text, std::vector<std::string> path)
  {
    std::vector<PrmStatement> statements;
    std::string               logical;
    std::vector<std::size_t>  offsets;
    std::size_t               position = 0;
    unsigned int              number = 0, start = 0;
    // A text ending in a line end has an empty last piece after it, which
    // is no line of the file (std::getline does not return it).
    while (position <= text.size())
    {
      const bool past_last_line = position == text.size();
      auto       end            = text.find('\n', position);
      if (end == std::string::npos)
        end = text.size();
      std::string line = text.substr(position, end - position);
      ++number;
      // comments: '#' up to the end of the line, unless escaped
      for (std::size_t i = 0; i < line.size(); ++i)
        if (line[i] == '#' && (i == 0 || line[i - 1] != '\\'))
        {
          line.erase(i);
          break;
        }
      while (!line.empty() &&
             (line.back() == ' ' || line.back() == '\t' || line.back() == '\r'))
        line.pop_back();
      if (logical.empty())
        start = number;
      const bool continued = !line.empty() && line.back() == '\\';
      if (continued)
        line.pop_back();
      for (std::size_t i = 0; i < line.size(); ++i)
      {
        logical += line[i];
        offsets.push_back(position + i);
      }
      position = end + 1;
      if (continued && position <= text.size())
        continue;
      if (!collapse_blanks(logical).empty())
      {
        PrmStatement s = classify(logical, offsets, path);
        s.first_line   = start;
        s.last_line    = number;
        s.unterminated = continued || past_last_line;
        statements.push_back(std::move(s));
      }
      logical.clear();
      offsets.clear();
    }
    return statements;
  }

  bool
  read_prm_text(const std::string &file, std::string &text)
  {
    std::ifstream in(file, std::ios::binary);
    if (!in.good())
      return false;
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
    return true;
  }
} // namespace granbath
