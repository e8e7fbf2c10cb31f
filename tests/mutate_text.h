// Random edits of a valid file's text, for the tests that a reader either parses what it is given or
// throws its FormatError: bytes replaced, inserted, erased, or the text cut short.
#pragma once

#include <random>
#include <string>

namespace hanimcap::test_util {

// `valid` with 1 to `max_edits` random edits; a new character is from `alphabet` (the format's own
// tokens) half of the time, any byte otherwise.
inline std::string MutateText(const std::string& valid, const std::string& alphabet, int max_edits, std::mt19937& rng) {
  std::string text = valid;
  const int edits = 1 + static_cast<int>(rng() % max_edits);
  for (int e = 0; e < edits && !text.empty(); ++e) {
    const size_t at = rng() % text.size();
    const char c = (rng() % 2) ? alphabet[rng() % alphabet.size()] : static_cast<char>(rng() % 256);
    switch (rng() % 7) {
      case 0:
      case 1:
        text[at] = c;
        break;
      case 2:
      case 3:
        text.insert(at, 1, c);
        break;
      case 4:
      case 5:
        text.erase(at, 1 + rng() % 8);
        break;
      default:
        text.erase(at);  // truncation
        break;
    }
  }
  return text;
}

}  // namespace hanimcap::test_util
