#include "pcvpc/procman/exec_line.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>

namespace pcvpc::procman {

namespace {

bool isNameStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool isNameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

std::size_t expandAt(const std::string& s, std::size_t i, std::string& out, const EnvLookup& lookup,
                     const std::string& whole);

// The default text of ${NAME:-text}: variables expand, `\c` stands for c, nothing else is special.
std::string expandText(const std::string& s, const EnvLookup& lookup, const std::string& whole) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    if (s[i] == '\\' && i + 1 < s.size()) {
      out += s[i + 1];
      i += 2;
    } else if (s[i] == '$') {
      i = expandAt(s, i, out, lookup, whole);
    } else {
      out += s[i++];
    }
  }
  return out;
}

// Expands the reference starting at s[i] == '$' into `out`; returns the index just after it.
std::size_t expandAt(const std::string& s, std::size_t i, std::string& out, const EnvLookup& lookup,
                     const std::string& whole) {
  std::size_t j = i + 1;
  std::string name;
  std::optional<std::string> fallback;
  if (j < s.size() && s[j] == '{') {
    std::size_t k = j + 1;
    while (k < s.size() && isNameChar(s[k])) name += s[k++];
    if (name.empty() || !isNameStart(name[0])) {
      throw ExecError("bad variable reference at \"" + s.substr(i, 12) + "\" in exec: " + whole);
    }
    if (k < s.size() && s[k] == '}') {
      j = k + 1;
    } else if (s.compare(k, 2, ":-") == 0) {
      int depth = 1;
      std::size_t e = k + 2;
      for (; e < s.size(); ++e) {
        if (s[e] == '\\') {
          ++e;
        } else if (s[e] == '$' && e + 1 < s.size() && s[e + 1] == '{') {
          ++depth;
          ++e;
        } else if (s[e] == '}' && --depth == 0) {
          break;
        }
      }
      if (e >= s.size()) throw ExecError("unterminated ${" + name + ":- in exec: " + whole);
      fallback = s.substr(k + 2, e - k - 2);
      j = e + 1;
    } else if (k >= s.size()) {
      throw ExecError("unterminated ${ in exec: " + whole);
    } else {
      throw ExecError("bad variable reference at \"" + s.substr(i, 12) + "\" in exec: " + whole);
    }
  } else if (j < s.size() && isNameStart(s[j])) {
    while (j < s.size() && isNameChar(s[j])) name += s[j++];
  } else {
    out += '$';
    return i + 1;
  }
  const std::optional<std::string> value = lookup(name);
  if (fallback && (!value || value->empty())) {
    out += expandText(*fallback, lookup, whole);
  } else if (!value) {
    throw ExecError("undefined variable ${" + name + "} in exec: " + whole);
  } else {
    out += *value;
  }
  return j;
}

struct Word {
  std::string text;
  // Length of the leading unquoted, unexpanded [A-Za-z_][A-Za-z0-9_]* run followed by '=', if any:
  // such a word is an assignment.
  std::size_t assign_name_len = 0;
};

class Splitter {
 public:
  Splitter(const std::string& s, const EnvLookup& lookup) : s_(s), lookup_(lookup) {}

  std::vector<Word> split() {
    std::vector<Word> words;
    for (;;) {
      while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
      if (i_ >= s_.size()) break;
      words.push_back(word());
    }
    return words;
  }

 private:
  Word word() {
    Word w;
    bool literal_prefix = true;  // still inside the leading plain-name run
    while (i_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[i_]))) {
      const char c = s_[i_];
      if (literal_prefix) {
        if (c == '=' && !w.text.empty()) {
          w.assign_name_len = w.text.size();
          literal_prefix = false;
          w.text += c;
          ++i_;
          continue;
        }
        if (!(w.text.empty() ? isNameStart(c) : isNameChar(c))) literal_prefix = false;
      }
      if (c == '\'') {
        const std::size_t end = s_.find('\'', i_ + 1);
        if (end == std::string::npos) throw ExecError("unterminated ' quote in exec: " + s_);
        w.text.append(s_, i_ + 1, end - i_ - 1);
        i_ = end + 1;
      } else if (c == '"') {
        ++i_;
        for (;;) {
          if (i_ >= s_.size()) throw ExecError("unterminated \" quote in exec: " + s_);
          const char d = s_[i_];
          if (d == '"') {
            ++i_;
            break;
          }
          if (d == '\\' && i_ + 1 < s_.size() &&
              (s_[i_ + 1] == '"' || s_[i_ + 1] == '\\' || s_[i_ + 1] == '$')) {
            w.text += s_[i_ + 1];
            i_ += 2;
          } else if (d == '$') {
            expand(w.text);
          } else {
            w.text += d;
            ++i_;
          }
        }
      } else if (c == '\\') {
        if (i_ + 1 < s_.size()) w.text += s_[i_ + 1];
        i_ += 2;
      } else if (c == '$') {
        expand(w.text);
      } else {
        w.text += c;
        ++i_;
      }
    }
    return w;
  }

  void expand(std::string& out) { i_ = expandAt(s_, i_, out, lookup_, s_); }

  const std::string& s_;
  const EnvLookup& lookup_;
  std::size_t i_ = 0;
};

}  // namespace

std::optional<std::string> processEnv(const std::string& name) {
  const char* v = std::getenv(name.c_str());
  if (v == nullptr) return std::nullopt;
  return std::string(v);
}

ExecLine parseExecLine(const std::string& exec, const EnvLookup& lookup) {
  const std::vector<Word> words = Splitter(exec, lookup).split();
  ExecLine line;
  std::size_t k = 0;
  for (; k < words.size() && words[k].assign_name_len > 0; ++k) {
    const Word& w = words[k];
    line.env.emplace_back(w.text.substr(0, w.assign_name_len),
                          w.text.substr(w.assign_name_len + 1));
  }
  for (; k < words.size(); ++k) line.argv.push_back(words[k].text);
  if (line.argv.empty()) throw ExecError("no program to run in exec: " + exec);
  if (line.argv[0].empty()) throw ExecError("empty program name in exec: " + exec);
  return line;
}

std::vector<std::string> childEnvironment(const std::vector<std::string>& base,
                                          const ExecLine& line) {
  std::vector<std::string> env = base;
  for (const auto& [name, value] : line.env) {
    const std::string prefix = name + "=";
    bool replaced = false;
    for (auto& e : env) {
      if (e.compare(0, prefix.size(), prefix) == 0) {
        e = prefix + value;
        replaced = true;
      }
    }
    if (!replaced) env.push_back(prefix + value);
  }
  return env;
}

std::string resolveProgram(const std::string& program, const std::string& path_value) {
  if (program.find('/') != std::string::npos) {
    struct stat st {};
    if (::stat(program.c_str(), &st) != 0 || !S_ISREG(st.st_mode) ||
        ::access(program.c_str(), X_OK) != 0) {
      throw ExecError("program not found or not executable: " + program);
    }
    return program;
  }
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = path_value.find(':', start);
    std::string dir = path_value.substr(start, end == std::string::npos ? end : end - start);
    if (dir.empty()) dir = ".";
    std::string candidate = dir + "/" + program;
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
        ::access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
    if (end == std::string::npos) break;
    start = end + 1;
  }
  throw ExecError("command not found: " + program + " (PATH=" + path_value + ")");
}

}  // namespace pcvpc::procman
