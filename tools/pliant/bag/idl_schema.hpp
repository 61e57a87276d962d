#pragma once
// The MCAP `omgidl` schema of a type: the IDL text of the type and of every type and
// constant it references, transitively, dependencies first, each inside its own module
// nesting — one self-contained IDL document that ecosystem tools (Foxglove's omgidl parser,
// Cyclone's idlc) parse without the original files.
//
// IdlCatalog reads the project's IDL subset (modules, structs with inheritance, enums,
// consts, typedefs, annotations, sequences, bounded strings, arrays; #include lines are
// skipped: the catalog holds every file) and keeps each declaration's source text verbatim
// (comments included) so units documented in member comments reach the viewer. A construct
// it does not know (union, bitset, ...) is an IdlError naming file:line.
//
// At build time idl_schema_gen runs the catalog over idl/*.idl and compiles the schema of
// every struct into the recorder (generated_idl_schemas()).

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace pliant::bag {

class IdlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class IdlCatalog {
 public:
  /// Parses one file's text; `file` names it in errors. Throws IdlError.
  void add(const std::string& file, const std::string& text);
  /// Every struct's scoped name ("pliant::sensing::Image"), sorted.
  std::vector<std::string> structs() const;
  /// The schema text of `scoped_name` (a struct, enum or typedef). Throws IdlError if unknown.
  std::string schema(const std::string& scoped_name) const;
  /// The scoped names `schema(name)` defines, in emission order (dependencies first).
  std::vector<std::string> closure(const std::string& scoped_name) const;

 private:
  struct Decl {
    std::string kind;  // struct, enum, const, typedef
    std::string name;  // scoped
    std::vector<std::string> scope;
    std::string text;
    std::vector<std::string> refs;  // identifiers as written (resolved later)
    std::string where;              // file:line
  };
  std::string resolve(const std::vector<std::string>& scope, const std::string& ref) const;
  std::map<std::string, Decl> decls_;
};

/// The schema of every struct of idl/, compiled in at build time (type name -> schema text);
/// defined in the generated source of the pliant_idl_schemas library.
const std::map<std::string, std::string>& generated_idl_schemas();

}  // namespace pliant::bag
