#pragma once
// A scene's choice entries as enums (Lethe's habit): each enum has one table
// of (value, word), from which its parameter's Selection pattern, its parse
// and the word it writes back (summary.json, messages) all come, so the
// words cannot drift apart. In the lowest layer because meshes/ and solver/
// both declare choices.

#include <array>
#include <stdexcept>
#include <string>
#include <utility>

namespace granbath
{
  template <typename E, std::size_t N>
  using ChoiceTable = std::array<std::pair<E, const char *>, N>;

  /// The word of \p value in \p table.
  template <typename E, std::size_t N>
  std::string
  choice_word(const E value, const ChoiceTable<E, N> &table)
  {
    for (const auto &[v, word] : table)
      if (v == value)
        return word;
    throw std::logic_error("a choice without a word in its table");
  }

  /// The value of \p word in \p table. The parameter's Selection pattern
  /// (choice_pattern) has checked the word, so another is a bug.
  template <typename E, std::size_t N>
  E
  parse_choice(const std::string &word, const ChoiceTable<E, N> &table)
  {
    for (const auto &[v, w] : table)
      if (word == w)
        return v;
    throw std::logic_error("'" + word + "' is not a word of this choice");
  }

  /// "a|b|c": the words of \p table as a dealii::Patterns::Selection wants
  /// them, in the table's order.
  template <typename E, std::size_t N>
  std::string
  choice_pattern(const ChoiceTable<E, N> &table)
  {
    std::string pattern;
    for (const auto &[v, word] : table)
      pattern += (pattern.empty() ? "" : "|") + std::string(word);
    return pattern;
  }
} // namespace granbath
