// The omgidl schema generator against idl/: every compiled type has a schema, the compiled
// table is what the catalog makes of today's idl/, each schema holds exactly the types it
// needs and parses on its own (Cyclone's idlc, an independent IDL compiler), and IDL the
// generator does not understand is an error naming file:line.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "pliant/idl/registry.hpp"
#include "tools/pliant/bag/idl_schema.hpp"

namespace pliant::bag {
namespace {

namespace fs = std::filesystem;

fs::path source_dir() {
  const char* s = std::getenv("PLIANT_SOURCE_DIR");
  return s ? fs::path(s) : fs::current_path();
}

IdlCatalog catalog_of_idl_dir() {
  IdlCatalog c;
  for (const auto& e : fs::directory_iterator(source_dir() / "idl")) {
    if (e.path().extension() != ".idl") continue;
    std::ifstream f(e.path());
    std::stringstream s;
    s << f.rdbuf();
    c.add(e.path().string(), s.str());
  }
  return c;
}

TEST(IdlSchema, EveryCompiledTypeHasItsSchemaAndTheTableIsCurrent) {
  pliant::idl::link_pliant_idl();
  const auto& table = generated_idl_schemas();
  const auto names = pliant::idl::TypeRegistry::instance().names();
  ASSERT_GT(names.size(), 30u);
  for (const auto& n : names) EXPECT_EQ(table.count(n), 1u) << n;
  const auto now = catalog_of_idl_dir();
  EXPECT_EQ(now.structs().size(), table.size());
  for (const auto& [name, text] : table) EXPECT_EQ(now.schema(name), text) << name << ": the build's table is stale";
}

TEST(IdlSchema, ASchemaHoldsItsDependenciesFirstAndNothingElse) {
  const auto c = catalog_of_idl_dir();
  const auto order = c.closure("pliant::sensing::TrackerMeasurement");
  const std::vector<std::string> want = {"pliant::common::Header", "pliant::common::Quaternion",
                                         "pliant::common::Vector3", "pliant::sensing::TrackerMeasurement",
                                         "pliant::sensing::TrackerToolStatus"};
  auto sorted = order;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, want);
  EXPECT_EQ(order.back(), "pliant::sensing::TrackerMeasurement");
  const auto text = c.schema("pliant::sensing::TrackerMeasurement");
  EXPECT_NE(text.find("module sensing {\nenum TrackerToolStatus {"), std::string::npos) << text;
  EXPECT_NE(text.find("@final\nstruct Header {"), std::string::npos) << text;
  EXPECT_NE(text.find("// m, coil centre in the tracker frame"), std::string::npos);  // units reach the viewer
  EXPECT_EQ(text.find("Wrench"), std::string::npos);
  // A bound given by a constant brings the constant.
  const auto image = c.schema("pliant::sensing::Image");
  EXPECT_NE(image.find("const uint32 IMAGE_MAX_BYTES"), std::string::npos) << image;
  EXPECT_LT(image.find("IMAGE_MAX_BYTES ="), image.find("struct Image"));
}

TEST(IdlSchema, EverySchemaCompilesAloneWithCyclonesIdlc) {
  const auto& table = generated_idl_schemas();
  const fs::path dir = fs::temp_directory_path() / ("pliant_idl_schema_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // One idlc run over every schema, each wrapped in a module of its own: inside schema_N,
  // "pliant::common::Header" resolves to schema_N::pliant::common::Header or to nothing, so a
  // schema lacking a definition fails exactly as it would alone (~25 ms per idlc process).
  std::ofstream all(dir / "all.idl");
  std::vector<std::pair<int, std::string>> first_line;  // where each schema starts
  int line = 1, n = 0;
  for (const auto& [name, text] : table) {
    first_line.emplace_back(line, name);
    all << "module schema_" << n++ << " {\n" << text << "};\n";
    line += 2 + static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  }
  all.close();
  const std::string cmd = "cd " + dir.string() + " && idlc -o . all.idl > log 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream log(dir / "log");
  std::stringstream l;
  l << log.rdbuf();
  EXPECT_EQ(rc, 0) << l.str();
  // Name the schema of the first line idlc complains about ("all.idl:LINE:...").
  const auto at = l.str().find("all.idl:");
  if (rc != 0 && at != std::string::npos) {
    const int bad = std::atoi(l.str().c_str() + at + 8);
    std::string name;
    for (const auto& [start, nm] : first_line) {
      if (start <= bad) name = nm;
    }
    ADD_FAILURE() << "the schema of " << name << " does not compile alone:\n" << table.at(name);
  }
  fs::remove_all(dir);
}

TEST(IdlSchema, UnsupportedOrMalformedIdlNamesFileAndLine) {
  auto error_of = [](const std::string& text) {
    IdlCatalog c;
    try {
      c.add("x.idl", text);
    } catch (const IdlError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error_of("module a {\n  union U switch (long) { case 1: long x; };\n};"),
            "x.idl:2: 'union' is not supported by the schema generator (the project's IDL subset)");
  EXPECT_EQ(error_of("module a {\nstruct S { long x; };\n"), "x.idl:3: expected '}', found ''");
  EXPECT_EQ(error_of("struct S { long x; }\nstruct T { long y; };"), "x.idl:2: ';' expected after '}'");
  EXPECT_EQ(error_of("/* open"), "x.idl:1: unterminated comment");
  IdlCatalog c;
  c.add("ok.idl", "module a { typedef sequence<double, 3> V; struct S { V v; ::a::V w; }; };");
  EXPECT_EQ(c.closure("a::S"), (std::vector<std::string>{"a::V", "a::S"}));
  EXPECT_THROW(c.schema("a::Missing"), IdlError);
}

}  // namespace
}  // namespace pliant::bag
