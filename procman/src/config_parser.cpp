// Recursive-descent reader for the procman config format; see config.hpp for the grammar.
#include <algorithm>
#include <cctype>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "pcvpc/procman/config.hpp"

namespace pcvpc::procman {

namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

const char* waitName(WaitFor w) { return w == WaitFor::kRunning ? "running" : "stopped"; }

std::string targetText(TargetKind kind, const std::string& name) {
  switch (kind) {
    case TargetKind::kCmd:
      return "cmd " + quoted(name);
    case TargetKind::kGroup:
      return "group " + quoted(name);
    case TargetKind::kEverything:
      break;
  }
  return "everything";
}

bool inGroup(const std::string& cmd_group, const std::string& path) {
  return cmd_group == path ||
         (cmd_group.size() > path.size() && cmd_group.compare(0, path.size(), path) == 0 &&
          cmd_group[path.size()] == '/');
}

enum class Tok { kIdentifier, kString, kInteger, kOpen, kClose, kAssign, kSemicolon, kEof };

struct Token {
  Tok type = Tok::kEof;
  std::string text;  // identifier / unescaped string / digits
  SourceLocation where;
};

std::string describeToken(const Token& t) {
  switch (t.type) {
    case Tok::kIdentifier:
      return "'" + t.text + "'";
    case Tok::kString:
      return "string " + quoted(t.text);
    case Tok::kInteger:
      return "integer " + t.text;
    case Tok::kOpen:
      return "'{'";
    case Tok::kClose:
      return "'}'";
    case Tok::kAssign:
      return "'='";
    case Tok::kSemicolon:
      return "';'";
    case Tok::kEof:
      break;
  }
  return "end of file";
}

class Parser {
 public:
  Parser(const std::string& text, std::string file) : text_(text), file_(std::move(file)) {
    std::string line;
    std::istringstream in(text_);
    while (std::getline(in, line)) lines_.push_back(line);
    config_.file = file_;
    advance();
  }

  Config parse() {
    while (next_.type != Tok::kEof) {
      const Token kw = expectIdentifier("expected 'cmd', 'group' or 'script'");
      if (kw.text == "cmd") {
        parseCommand("");
      } else if (kw.text == "group") {
        parseGroup("");
      } else if (kw.text == "script") {
        parseScript();
      } else {
        fail(kw.where, "expected 'cmd', 'group' or 'script', found " + describeToken(kw));
      }
    }
    crossCheck();
    return std::move(config_);
  }

 private:
  // ---- lexer ----
  char peekChar(std::size_t ahead = 0) const {
    return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0';
  }
  bool atEnd() const { return pos_ >= text_.size(); }
  char getChar() {
    const char c = text_[pos_++];
    if (c == '\n') {
      ++line_;
      col_ = 1;
    } else {
      ++col_;
    }
    return c;
  }

  Token lex() {
    for (;;) {
      while (!atEnd() && std::isspace(static_cast<unsigned char>(peekChar()))) getChar();
      if (!atEnd() && peekChar() == '#') {
        while (!atEnd() && peekChar() != '\n') getChar();
        continue;
      }
      break;
    }
    Token t;
    t.where = {line_, col_};
    if (atEnd()) return t;
    const char c = peekChar();
    switch (c) {
      case '{':
        getChar();
        t.type = Tok::kOpen;
        return t;
      case '}':
        getChar();
        t.type = Tok::kClose;
        return t;
      case '=':
        getChar();
        t.type = Tok::kAssign;
        return t;
      case ';':
        getChar();
        t.type = Tok::kSemicolon;
        return t;
      default:
        break;
    }
    if (c == '"') {
      getChar();
      t.type = Tok::kString;
      for (;;) {
        if (atEnd() || peekChar() == '\n') fail(t.where, "unterminated string");
        char d = getChar();
        if (d == '"') break;
        if (d == '\\') {
          if (atEnd() || peekChar() == '\n') fail(t.where, "unterminated string");
          d = getChar();
          if (d == 'n')
            d = '\n';
          else if (d == 't')
            d = '\t';
          else if (d == 'r')
            d = '\r';
        }
        t.text += d;
      }
      return t;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      t.type = Tok::kIdentifier;
      while (!atEnd() && (std::isalnum(static_cast<unsigned char>(peekChar())) ||
                          peekChar() == '_' || peekChar() == '-')) {
        t.text += getChar();
      }
      return t;
    }
    if (std::isdigit(static_cast<unsigned char>(c))) {
      t.type = Tok::kInteger;
      while (!atEnd() && std::isdigit(static_cast<unsigned char>(peekChar()))) t.text += getChar();
      if (!atEnd() && (std::isalpha(static_cast<unsigned char>(peekChar())) || peekChar() == '.')) {
        fail(t.where, "malformed integer (only unsigned decimal integers are allowed)");
      }
      return t;
    }
    if (c == '-' && std::isdigit(static_cast<unsigned char>(peekChar(1)))) {
      fail(t.where, "negative numbers are not allowed");
    }
    fail(t.where, std::string("invalid character '") + c + "'");
  }

  // ---- token stream ----
  Token advance() {
    Token cur = next_;
    next_ = lex();
    return cur;
  }
  bool peekIs(Tok type) const { return next_.type == type; }
  bool peekIdentifier(const char* word) const {
    return next_.type == Tok::kIdentifier && next_.text == word;
  }
  Token expect(Tok type, const std::string& what) {
    if (next_.type != type) fail(next_.where, what + ", found " + describeToken(next_));
    return advance();
  }
  Token expectIdentifier(const std::string& what) { return expect(Tok::kIdentifier, what); }
  Token expectOneOf(const std::vector<std::string>& words, const std::string& what) {
    if (next_.type == Tok::kIdentifier) {
      for (const auto& w : words) {
        if (next_.text == w) return advance();
      }
    }
    fail(next_.where, what + ", found " + describeToken(next_));
  }
  Token expectName(const std::string& kind) {
    Token t = expect(Tok::kString, "expected " + kind + " name string");
    if (t.text.empty() || t.text.find_first_not_of(" \t") == std::string::npos) {
      fail(t.where, "empty " + kind + " name");
    }
    if (kind != "script" && t.text.find('/') != std::string::npos) {
      fail(t.where, "'/' is not allowed in a " + kind + " name");
    }
    return t;
  }
  WaitFor expectStatus() {
    const Token t = expect(Tok::kString, "expected \"running\" or \"stopped\"");
    if (t.text == "running") return WaitFor::kRunning;
    if (t.text == "stopped") return WaitFor::kStopped;
    fail(t.where, "expected \"running\" or \"stopped\", found " + describeToken(t));
  }

  [[noreturn]] void fail(SourceLocation where, const std::string& message) const {
    const std::string line = where.line >= 1 && where.line <= static_cast<int>(lines_.size())
                                 ? lines_[where.line - 1]
                                 : "";
    throw ParseError(file_, where, message, line);
  }

  // ---- grammar ----
  void parseCommand(const std::string& group) {
    const Token name = expectName("command");
    CommandSpec cmd;
    cmd.name = name.text;
    cmd.group = group;
    cmd.where = name.where;
    if (const int prev = config_.findCommand(cmd.name); prev >= 0) {
      fail(name.where, "duplicate command " + quoted(cmd.name) + " (first defined at line " +
                           std::to_string(config_.commands[prev].where.line) + ")");
    }
    expect(Tok::kOpen, "expected '{' after command name");
    std::set<std::string> seen;
    bool has_exec = false;
    while (!peekIs(Tok::kClose)) {
      const Token attr = expectIdentifier("expected an attribute name or '}'");
      static const std::map<std::string, Tok> kAttributes = {
          {"exec", Tok::kString},         {"host", Tok::kString},
          {"deputy", Tok::kString},       {"auto_respawn", Tok::kString},
          {"stop_signal", Tok::kInteger}, {"stop_time_allowed", Tok::kInteger}};
      const auto it = kAttributes.find(attr.text);
      if (it == kAttributes.end()) {
        fail(attr.where, "unknown attribute '" + attr.text +
                             "' (expected exec, host, deputy, auto_respawn, stop_signal or "
                             "stop_time_allowed)");
      }
      if (!seen.insert(attr.text).second) {
        fail(attr.where, "attribute '" + attr.text + "' given twice");
      }
      expect(Tok::kAssign, "expected '=' after '" + attr.text + "'");
      const Token value =
          expect(it->second, it->second == Tok::kString
                                 ? "expected a string value for '" + attr.text + "'"
                                 : "expected an integer value for '" + attr.text + "'");
      expect(Tok::kSemicolon, "expected ';' after the value of '" + attr.text + "'");
      if (attr.text == "exec") {
        if (value.text.find_first_not_of(" \t") == std::string::npos) {
          fail(value.where, "empty exec");
        }
        cmd.exec = value.text;
        has_exec = true;
      } else if (attr.text == "host" || attr.text == "deputy") {
        cmd.host = value.text;
      } else if (attr.text == "auto_respawn") {
        if (value.text != "true" && value.text != "false") {
          fail(value.where,
               "auto_respawn must be \"true\" or \"false\", found " + describeToken(value));
        }
        cmd.auto_respawn = value.text == "true";
      } else {
        const long long v = value.text.size() > 9 ? 1000000000LL : std::stoll(value.text);
        if (attr.text == "stop_signal") {
          if (v < 1 || v > 64) fail(value.where, "stop_signal must be in [1, 64]");
          cmd.stop_signal = static_cast<int>(v);
        } else {
          if (v < 1 || v > 3600) fail(value.where, "stop_time_allowed must be in [1, 3600] s");
          cmd.stop_time_allowed_s = static_cast<int>(v);
        }
      }
    }
    const Token close = advance();
    if (!has_exec) {
      fail(close.where, "command " + quoted(cmd.name) + " has no exec attribute");
    }
    config_.commands.push_back(std::move(cmd));
  }

  void parseGroup(const std::string& parent) {
    const Token name = expectName("group");
    const std::string path = parent.empty() ? name.text : parent + "/" + name.text;
    if (!config_.hasGroup(path)) config_.groups.push_back(path);
    expect(Tok::kOpen, "expected '{' after group name");
    while (!peekIs(Tok::kClose)) {
      const Token kw = next_;
      if (kw.type != Tok::kIdentifier || (kw.text != "cmd" && kw.text != "group")) {
        fail(kw.where, "expected 'cmd', 'group' or '}', found " + describeToken(kw));
      }
      advance();
      if (kw.text == "cmd") {
        parseCommand(path);
      } else {
        parseGroup(path);
      }
    }
    advance();
  }

  void parseTargetInto(ScriptAction& a) {
    const Token kind =
        expectOneOf({"cmd", "group", "everything"}, "expected 'cmd', 'group' or 'everything'");
    if (kind.text == "everything") {
      a.target = TargetKind::kEverything;
      a.name_where = kind.where;
      return;
    }
    a.target = kind.text == "cmd" ? TargetKind::kCmd : TargetKind::kGroup;
    const Token name = expect(Tok::kString, "expected " + kind.text + " name string");
    a.name = name.text;
    a.name_where = name.where;
  }

  void parseScript() {
    const Token name = expectName("script");
    if (config_.findScript(name.text) != nullptr) {
      fail(name.where, "duplicate script " + quoted(name.text));
    }
    Script script;
    script.name = name.text;
    script.where = name.where;
    expect(Tok::kOpen, "expected '{' after script name");
    while (!peekIs(Tok::kClose)) {
      const Token kw = next_;
      if (kw.type != Tok::kIdentifier) {
        fail(kw.where,
             "expected a script action (start, stop, restart, wait, run_script) or '}', "
             "found " +
                 describeToken(kw));
      }
      advance();
      ScriptAction a;
      a.where = kw.where;
      if (kw.text == "start" || kw.text == "stop" || kw.text == "restart") {
        a.type = kw.text == "start"  ? ScriptAction::Type::kStart
                 : kw.text == "stop" ? ScriptAction::Type::kStop
                                     : ScriptAction::Type::kRestart;
        parseTargetInto(a);
        if (peekIdentifier("wait")) {
          advance();
          const Token status_tok = next_;
          a.wait = expectStatus();
          if (a.type == ScriptAction::Type::kStop && a.wait == WaitFor::kRunning) {
            fail(status_tok.where, "'stop ... wait' can only wait for \"stopped\"");
          }
        } else if (!peekIs(Tok::kSemicolon)) {
          fail(next_.where, "expected ';' or 'wait', found " + describeToken(next_));
        }
      } else if (kw.text == "wait") {
        const Token kind = expectOneOf({"ms", "cmd", "group"}, "expected 'ms', 'cmd' or 'group'");
        if (kind.text == "ms") {
          a.type = ScriptAction::Type::kWaitMs;
          const Token ms = expect(Tok::kInteger, "expected milliseconds (an integer)");
          if (ms.text.size() > 9) fail(ms.where, "wait ms must be at most 999999999");
          a.ms = std::stoll(ms.text);
        } else {
          a.type = ScriptAction::Type::kWaitStatus;
          a.target = kind.text == "cmd" ? TargetKind::kCmd : TargetKind::kGroup;
          const Token target = expect(Tok::kString, "expected " + kind.text + " name string");
          a.name = target.text;
          a.name_where = target.where;
          const Token status_kw = expectOneOf({"status"}, "expected 'status'");
          (void)status_kw;
          a.wait = expectStatus();
        }
      } else if (kw.text == "run_script") {
        a.type = ScriptAction::Type::kRunScript;
        const Token target = expect(Tok::kString, "expected script name string");
        a.name = target.text;
        a.name_where = target.where;
      } else {
        fail(kw.where, "unknown script command '" + kw.text +
                           "' (expected start, stop, restart, wait or run_script)");
      }
      expect(Tok::kSemicolon, "expected ';' after script action");
      script.actions.push_back(std::move(a));
    }
    advance();
    config_.scripts.push_back(std::move(script));
  }

  void crossCheck() const {
    for (const Script& s : config_.scripts) {
      for (const ScriptAction& a : s.actions) {
        if (a.type == ScriptAction::Type::kWaitMs) continue;
        if (a.type == ScriptAction::Type::kRunScript) {
          if (config_.findScript(a.name) == nullptr) {
            fail(a.name_where, "unknown script " + quoted(a.name));
          }
          continue;
        }
        if (a.target == TargetKind::kCmd && config_.findCommand(a.name) < 0) {
          fail(a.name_where, "unknown command " + quoted(a.name));
        }
        if (a.target == TargetKind::kGroup && !config_.hasGroup(a.name)) {
          fail(a.name_where, "unknown group " + quoted(a.name) +
                                 " (nested groups are named by their path, e.g. \"outer/inner\")");
        }
      }
    }
    // run_script cycles: depth-first search with an explicit on-stack set.
    std::set<std::string> done;
    std::vector<std::string> stack;
    std::function<void(const Script&)> visit = [&](const Script& s) {
      stack.push_back(s.name);
      for (const ScriptAction& a : s.actions) {
        if (a.type != ScriptAction::Type::kRunScript) continue;
        for (const auto& on_stack : stack) {
          if (on_stack == a.name) fail(a.name_where, "run_script cycle through " + quoted(a.name));
        }
        if (done.count(a.name) == 0) visit(*config_.findScript(a.name));
      }
      stack.pop_back();
      done.insert(s.name);
    };
    for (const Script& s : config_.scripts) {
      if (done.count(s.name) == 0) visit(s);
    }
  }

  const std::string& text_;
  std::string file_;
  std::vector<std::string> lines_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int col_ = 1;
  Token next_;
  Config config_;
};

}  // namespace

std::string ScriptAction::describe() const {
  switch (type) {
    case Type::kStart:
    case Type::kStop:
    case Type::kRestart: {
      std::string s = type == Type::kStart ? "start " : type == Type::kStop ? "stop " : "restart ";
      s += targetText(target, name);
      if (wait != WaitFor::kNone) s += std::string(" wait \"") + waitName(wait) + "\"";
      return s;
    }
    case Type::kWaitMs:
      return "wait ms " + std::to_string(ms);
    case Type::kWaitStatus:
      return "wait " + targetText(target, name) + " status \"" + waitName(wait) + "\"";
    case Type::kRunScript:
      break;
  }
  return "run_script " + quoted(name);
}

int Config::findCommand(const std::string& name) const {
  for (std::size_t i = 0; i < commands.size(); ++i) {
    if (commands[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

bool Config::hasGroup(const std::string& path) const {
  for (const auto& g : groups) {
    if (g == path) return true;
  }
  return false;
}

const Script* Config::findScript(const std::string& name) const {
  for (const auto& s : scripts) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::vector<std::size_t> Config::commandsIn(TargetKind kind, const std::string& name) const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < commands.size(); ++i) {
    const bool match = kind == TargetKind::kEverything ||
                       (kind == TargetKind::kCmd && commands[i].name == name) ||
                       (kind == TargetKind::kGroup && inGroup(commands[i].group, name));
    if (match) out.push_back(i);
  }
  return out;
}

Config Config::forHost(const std::string& host) const {
  Config out;
  out.file = file;
  out.groups = groups;
  for (const CommandSpec& c : commands) {
    if (c.host == host) out.commands.push_back(c);
  }
  for (const Script& s : scripts) {
    Script kept{s.name, {}, s.where};
    for (const ScriptAction& a : s.actions) {
      const bool on_cmd = a.type != ScriptAction::Type::kWaitMs &&
                          a.type != ScriptAction::Type::kRunScript && a.target == TargetKind::kCmd;
      if (on_cmd && out.findCommand(a.name) < 0) continue;  // another host's command
      kept.actions.push_back(a);
    }
    out.scripts.push_back(std::move(kept));
  }
  return out;
}

std::vector<std::string> Config::hosts() const {
  std::vector<std::string> out;
  for (const CommandSpec& c : commands) {
    if (std::find(out.begin(), out.end(), c.host) == out.end()) out.push_back(c.host);
  }
  return out;
}

ParseError::ParseError(std::string file, SourceLocation where, std::string message,
                       std::string source_line)
    : std::runtime_error(file + ":" + std::to_string(where.line) + ":" +
                         std::to_string(where.column) + ": error: " + message),
      file_(std::move(file)),
      where_(where),
      message_(std::move(message)),
      source_line_(std::move(source_line)) {}

std::string ParseError::withContext() const {
  std::string s = what();
  if (where_.line > 0) {
    s += "\n  " + source_line_ + "\n  ";
    for (int i = 1; i < where_.column && i <= static_cast<int>(source_line_.size()); ++i) {
      s += source_line_[i - 1] == '\t' ? '\t' : ' ';
    }
    s += "^";
  }
  return s;
}

Config parseConfig(const std::string& text, const std::string& file_name) {
  return Parser(text, file_name).parse();
}

Config loadConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ParseError(path, {0, 0}, "cannot open file", "");
  std::ostringstream buf;
  buf << in.rdbuf();
  return parseConfig(buf.str(), path);
}

}  // namespace pcvpc::procman
