#pragma once
// The one reading of a parameter file's text as deal.II's ParameterHandler
// reads it: comments, '\' continuations, subsection / end / set / include.
// deal.II parses the file itself; the scene parser reads the text once more
// for what deal.II does not check (an entry set twice, an include cycle,
// includes relative to the scene file) and --record for where the text of
// Expectations/Checks sits in the file. Both read it through this lexer so
// that they agree with each other on what a statement is.

#include <cstddef>
#include <string>
#include <vector>

namespace granbath
{
  /// One logical line of a parameter file: physical lines joined at their
  /// continuations, comments removed.
  struct PrmStatement
  {
    enum class Kind
    {
      subsection, ///< `subsection NAME`
      end,        ///< `end` alone
      set,        ///< `set NAME = VALUE`
      include,    ///< `include FILE`, FILE not empty
      other       ///< anything else (deal.II reports what it cannot parse)
    };
    Kind kind = Kind::other;
    /// Physical lines (from 1) of its first and last part.
    unsigned int first_line = 0, last_line = 0;
    /// The subsections around it, outermost first (for `subsection` the
    /// enclosing ones, without itself).
    std::vector<std::string> path;
    /// The subsection's name, the entry's name (up to its first '=', all of
    /// the statement without one) or the included file, blanks collapsed.
    std::string name;
    /// `set` with a '=': the text after it as written (leading blanks
    /// included), and for each of its characters the offset in the file's
    /// text.
    bool                     has_value = false;
    std::string              value;
    std::vector<std::size_t> value_offsets;
    /// Its last physical line ended in a continuation at the end of the
    /// text: deal.II never reads such a statement.
    bool unterminated = false;
  };

  /// The statements of \p text, a parameter file's contents, in order;
  /// blank ones left out. \p path: the subsections open where the text is
  /// read (an included file is read inside the including one's, and its
  /// `end` may close them as deal.II's would).
  std::vector<PrmStatement>
  prm_statements(const std::string &text, std::vector<std::string> path = {});

  /// The contents of \p file, or false if it cannot be read.
  bool
  read_prm_text(const std::string &file, std::string &text);
} // namespace granbath
