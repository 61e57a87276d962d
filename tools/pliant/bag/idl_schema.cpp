#include "tools/pliant/bag/idl_schema.hpp"

#include <algorithm>
#include <cctype>
#include <functional>
#include <set>

#include <fmt/format.h>

namespace pliant::bag {

namespace {

struct Token {
  enum Kind { kIdent, kNumber, kString, kPunct, kAt, kEnd } kind;
  std::string text;
  std::size_t begin, end;  // offsets in the source
  int line;
};

std::vector<Token> tokenize(const std::string& file, const std::string& s) {
  std::vector<Token> out;
  std::size_t i = 0;
  int line = 1;
  auto fail = [&](const std::string& what) { throw IdlError(fmt::format("{}:{}: {}", file, line, what)); };
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') {
      ++line, ++i;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '/' && i + 1 < s.size() && s[i + 1] == '/') {
      while (i < s.size() && s[i] != '\n') ++i;
    } else if (c == '/' && i + 1 < s.size() && s[i + 1] == '*') {
      const auto e = s.find("*/", i + 2);
      if (e == std::string::npos) fail("unterminated comment");
      line += static_cast<int>(std::count(s.begin() + static_cast<long>(i), s.begin() + static_cast<long>(e), '\n'));
      i = e + 2;
    } else if (c == '#') {  // preprocessor line (#include): the catalog holds every file
      while (i < s.size() && s[i] != '\n') ++i;
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_' ||
               (c == ':' && i + 1 < s.size() && s[i + 1] == ':')) {
      const std::size_t b = i;
      for (;;) {
        if (i + 1 < s.size() && s[i] == ':' && s[i + 1] == ':') {
          i += 2;
        } else if (i < s.size() && (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_')) {
          ++i;
        } else {
          break;
        }
      }
      out.push_back({Token::kIdent, s.substr(b, i - b), b, i, line});
    } else if (std::isdigit(static_cast<unsigned char>(c))) {
      const std::size_t b = i;
      while (i < s.size() && (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '.')) ++i;
      out.push_back({Token::kNumber, s.substr(b, i - b), b, i, line});
    } else if (c == '"' || c == '\'') {
      const std::size_t b = i++;
      while (i < s.size() && s[i] != c) i += s[i] == '\\' ? 2 : 1;
      if (i >= s.size()) fail("unterminated literal");
      ++i;
      out.push_back({Token::kString, s.substr(b, i - b), b, i, line});
    } else if (c == '@') {
      out.push_back({Token::kAt, "@", i, i + 1, line});
      ++i;
    } else {
      out.push_back({Token::kPunct, std::string(1, c), i, i + 1, line});
      ++i;
    }
  }
  out.push_back({Token::kEnd, "", s.size(), s.size(), line});
  return out;
}

std::string join(const std::vector<std::string>& scope, const std::string& name) {
  std::string out;
  for (const auto& s : scope) out += s + "::";
  return out + name;
}

}  // namespace

void IdlCatalog::add(const std::string& file, const std::string& text) {
  const auto toks = tokenize(file, text);
  std::size_t i = 0;
  auto where = [&](std::size_t k) { return fmt::format("{}:{}", file, toks[k].line); };
  auto fail = [&](std::size_t k, const std::string& what) { throw IdlError(fmt::format("{}: {}", where(k), what)); };
  auto expect = [&](const std::string& p) {
    if (toks[i].text != p) fail(i, fmt::format("expected '{}', found '{}'", p, toks[i].text));
    ++i;
  };
  // Skips a balanced (...) / {...} group starting at i.
  auto skip_group = [&](const std::string& open, const std::string& close) {
    int depth = 0;
    do {
      if (toks[i].kind == Token::kEnd) fail(i, fmt::format("unbalanced '{}'", open));
      if (toks[i].text == open) ++depth;
      if (toks[i].text == close) --depth;
      ++i;
    } while (depth > 0);
  };
  auto add_decl = [&](const std::string& kind, const std::vector<std::string>& scope, const std::string& name,
                      std::size_t first, std::size_t last /* the ';' */) {
    Decl d;
    d.kind = kind;
    d.name = join(scope, name);
    d.scope = scope;
    d.text = text.substr(toks[first].begin, toks[last].end - toks[first].begin);
    d.where = where(first);
    for (std::size_t k = first; k < last; ++k) {
      if (toks[k].kind == Token::kIdent && toks[k].text != name) d.refs.push_back(toks[k].text);
    }
    if (decls_.count(d.name) && decls_.at(d.name).text != d.text) {
      fail(first, fmt::format("{} is already defined differently at {}", d.name, decls_.at(d.name).where));
    }
    decls_[d.name] = std::move(d);
  };

  std::function<void(const std::vector<std::string>&)> block = [&](const std::vector<std::string>& scope) {
    for (;;) {
      const std::size_t first = i;
      while (toks[i].kind == Token::kAt) {  // annotations: @final, @key, @bit_bound(8), ...
        ++i;
        if (toks[i].kind != Token::kIdent) fail(i, "annotation name expected after '@'");
        ++i;
        if (toks[i].text == "(") skip_group("(", ")");
      }
      const Token& t = toks[i];
      if (t.kind == Token::kEnd || t.text == "}") {
        if (i != first) fail(first, "annotation without a declaration");
        return;
      }
      if (t.text == "module") {
        ++i;
        if (toks[i].kind != Token::kIdent) fail(i, "module name expected");
        auto inner = scope;
        inner.push_back(toks[i++].text);
        expect("{");
        block(inner);
        expect("}");
        expect(";");
      } else if (t.text == "struct" || t.text == "enum") {
        ++i;
        if (toks[i].kind != Token::kIdent) fail(i, t.text + " name expected");
        const std::string name = toks[i++].text;
        if (toks[i].text == ";") {  // forward declaration
          ++i;
          continue;
        }
        while (toks[i].text != "{") {
          if (toks[i].kind == Token::kEnd) fail(first, "'{' expected");
          ++i;  // ": Base"
        }
        skip_group("{", "}");
        if (toks[i].text != ";") fail(i, "';' expected after '}'");
        add_decl(t.text, scope, name, first, i);
        ++i;
      } else if (t.text == "const" || t.text == "typedef") {
        const std::string kind = t.text;
        std::size_t k = i + 1;
        std::string name;
        int angle = 0, square = 0;
        for (; toks[k].text != ";"; ++k) {
          if (toks[k].kind == Token::kEnd) fail(first, "';' expected");
          const auto& x = toks[k].text;
          if (x == "<") ++angle;
          if (x == ">") --angle;
          if (x == "[") ++square;
          if (x == "]") --square;
          if (kind == "const" && x == "=") break;
          if (toks[k].kind == Token::kIdent && angle == 0 && square == 0) name = x;
        }
        while (toks[k].text != ";") {
          if (toks[k].kind == Token::kEnd) fail(first, "';' expected");
          ++k;
        }
        if (name.empty()) fail(first, kind + " without a name");
        i = k;
        add_decl(kind, scope, name, first, i);
        ++i;
      } else if (t.text == "union" || t.text == "bitset" || t.text == "bitmask" || t.text == "interface" ||
                 t.text == "exception" || t.text == "valuetype") {
        fail(i, fmt::format("'{}' is not supported by the schema generator (the project's IDL subset)", t.text));
      } else {
        fail(i, fmt::format("unexpected '{}'", t.text));
      }
    }
  };
  block({});
  if (toks[i].kind != Token::kEnd) fail(i, "unbalanced '}'");
}

std::vector<std::string> IdlCatalog::structs() const {
  std::vector<std::string> out;
  for (const auto& [name, d] : decls_) {
    if (d.kind == "struct") out.push_back(name);
  }
  return out;
}

std::string IdlCatalog::resolve(const std::vector<std::string>& scope, const std::string& ref) const {
  if (ref.rfind("::", 0) == 0) return decls_.count(ref.substr(2)) ? ref.substr(2) : "";
  for (std::size_t n = scope.size() + 1; n-- > 0;) {
    const std::string candidate = join(std::vector<std::string>(scope.begin(), scope.begin() + static_cast<long>(n)), ref);
    if (decls_.count(candidate)) return candidate;
  }
  return "";
}

std::vector<std::string> IdlCatalog::closure(const std::string& scoped_name) const {
  if (!decls_.count(scoped_name)) throw IdlError(fmt::format("no IDL declaration of '{}'", scoped_name));
  std::vector<std::string> order;
  std::set<std::string> done, active;
  std::function<void(const std::string&)> visit = [&](const std::string& n) {
    if (done.count(n) || active.count(n)) return;  // recursion (sequence of itself) stops here
    active.insert(n);
    const Decl& d = decls_.at(n);
    for (const auto& r : d.refs) {
      const std::string target = resolve(d.scope, r);
      if (!target.empty() && target != n) visit(target);
    }
    active.erase(n);
    done.insert(n);
    order.push_back(n);
  };
  visit(scoped_name);
  return order;
}

std::string IdlCatalog::schema(const std::string& scoped_name) const {
  std::string out = fmt::format("// {} and the types it uses (pliant idl/)\n", scoped_name);
  for (const auto& n : closure(scoped_name)) {
    const Decl& d = decls_.at(n);
    std::string open, close;
    for (const auto& m : d.scope) {
      open += "module " + m + " {\n";
      close += "};\n";
    }
    out += "\n" + open + d.text + "\n" + close;
  }
  return out;
}

}  // namespace pliant::bag
