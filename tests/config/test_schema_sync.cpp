// The C++ reader and schemas/job.schema.json describe the same layout: every key of a resolved
// manifest is declared in the schema at that place, every schema default is the value the reader
// fills in, and a key is required by the reader exactly when the schema requires it.
#include <gtest/gtest.h>

#include <map>

#include "config_test_util.hpp"

namespace spoutdem::config::test {
namespace {

class Schema {
 public:
  Schema()
      : root_(Json::parse(
            testutil::read_file(testutil::source_dir() / "schemas" / "job.schema.json"))) {}

  /// Follows "$ref": "#/$defs/NAME" (the only form the schema uses).
  const Json& deref(const Json& node) const {
    if (!node.contains("$ref")) return node;
    const std::string ref = node.at("$ref").get<std::string>();
    EXPECT_EQ(ref.rfind("#/$defs/", 0), 0u) << ref;
    return deref(root_.at("$defs").at(ref.substr(8)));
  }

  /// The object schemas that apply to an instance: the node itself and, for a oneOf keyed by
  /// "kind", the alternative whose kind matches.
  std::vector<const Json*> object_schemas(const Json& node, const Json& instance) const {
    const Json& n = deref(node);
    std::vector<const Json*> out{&n};
    if (n.contains("oneOf")) {
      for (const Json& alt : n.at("oneOf")) {
        const Json& a = deref(alt);
        if (a.at("properties").at("kind").at("const") == instance.value("kind", Json())) {
          out.push_back(&a);
        }
      }
    }
    return out;
  }

  const Json& root() const { return root_; }

 private:
  Json root_;
};

/// Walks resolved (and the input it came from) along the schema.
void walk(const Schema& schema, const Json& node, const Json& resolved, const Json* input,
          const std::string& pointer) {
  if (resolved.is_array()) {
    const Json& n = schema.deref(node);
    if (!n.contains("items")) return;
    for (std::size_t i = 0; i < resolved.size(); ++i) {
      walk(schema, n.at("items"), resolved[i], input ? &(*input)[i] : nullptr,
           pointer + "/" + std::to_string(i));
    }
    return;
  }
  if (!resolved.is_object()) return;
  std::map<std::string, const Json*> props;
  bool closed = false;  // additionalProperties false (on the oneOf alternative, if any)
  for (const Json* s : schema.object_schemas(node, resolved)) {
    closed |= s->value("additionalProperties", true) == false;
    if (s->contains("properties"))
      for (const auto& [k, v] : s->at("properties").items()) props[k] = &v;
  }
  EXPECT_TRUE(closed) << pointer << " allows unknown keys in the schema";
  for (const auto& [key, value] : resolved.items()) {
    EXPECT_TRUE(props.contains(key)) << pointer << "/" << key << " is not in the schema";
  }
  for (const auto& [key, sub] : props) {
    std::string p = pointer;
    p += "/";
    p += key;
    const bool given = input != nullptr && input->contains(key);
    if (!resolved.contains(key)) {
      EXPECT_FALSE(sub->contains("default")) << p << " has a schema default but is not filled in";
      continue;
    }
    if (sub->contains("default") && !given) {
      EXPECT_EQ(resolved.at(key), sub->at("default")) << p << ": reader and schema defaults differ";
    }
    walk(schema, *sub, resolved.at(key), given ? &input->at(key) : nullptr, p);
  }
}

TEST(SchemaSync, ResolvedManifestsFollowTheSchemaAndItsDefaults) {
  const Schema schema;
  const std::string with_gas_and_spray = edited(minimal_text(), [](Json& j) {
    j["gas"] = {{"grid", {{"nx", 2}, {"ny", 1}, {"nz", 4}}}};
    j["spray"] = Json::parse(
        R"({"nozzles": [{"position_m": [0.07, 0.007, 0.0], "mass_rate_kg_s": 0.001,
                          "droplet_diameter_m": 2.35e-4}]})");
    j["particles"]["size_distribution"] =
        Json::parse(R"({"kind": "mixture", "components": [{"diameter_m": 0.002, "fraction": 1}]})");
  });
  const std::string normal = edited(minimal_text(), [](Json& j) {
    j["particles"]["size_distribution"] =
        Json::parse(R"({"kind": "normal", "mean_m": 0.002, "sd_m": 0.0002})");
  });
  const std::string soft = edited(minimal_text(), [](Json& j) {
    j["id"] = "soft";
    j["collisions"]["model"] = "soft_sphere";
  });
  for (const std::string& text : {minimal_text(), full_text(), with_gas_and_spray, normal, soft}) {
    const Json input = Json::parse(text);
    SCOPED_TRACE(input.at("id").get<std::string>());
    const Json resolved = Json::parse(parse_manifest(text, "t").resolved_json);
    walk(schema, schema.root(), resolved, &input, "");
  }
}

/// Every key path of a JSON document (objects only; array elements are walked, not removed).
void key_paths(const Json& j, const std::string& pointer, std::vector<std::string>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      std::string p = pointer;
      p += "/";
      p += k;
      out.push_back(p);
      key_paths(v, p, out);
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i)
      key_paths(j[i], pointer + "/" + std::to_string(i), out);
  }
}

/// Whether the schema requires the last key of pointer in its parent object.
bool schema_requires(const Schema& schema, const Json& doc, const std::string& pointer) {
  const Json::json_pointer ptr(pointer);
  const Json::json_pointer parent = ptr.parent_pointer();
  // Find the schema node of the parent by walking the tokens.
  const Json* node = &schema.root();
  const Json* inst = &doc;
  std::vector<std::string> tokens;
  for (Json::json_pointer p = parent; !p.empty(); p = p.parent_pointer())
    tokens.insert(tokens.begin(), p.back());
  for (const std::string& t : tokens) {
    const Json& n = schema.deref(*node);
    if (inst->is_array()) {
      node = &n.at("items");
      inst = &(*inst)[std::stoul(t)];
      continue;
    }
    const Json* next = nullptr;
    for (const Json* s : schema.object_schemas(n, *inst))
      if (s->contains("properties") && s->at("properties").contains(t))
        next = &s->at("properties").at(t);
    EXPECT_NE(next, nullptr) << pointer;
    if (next == nullptr) return false;
    node = next;
    inst = &inst->at(t);
  }
  for (const Json* s : schema.object_schemas(*node, *inst)) {
    if (!s->contains("required")) continue;
    for (const Json& r : s->at("required"))
      if (r == ptr.back()) return true;
  }
  return false;
}

TEST(SchemaSync, ReaderRequiresExactlyWhatTheSchemaRequires) {
  const Schema schema;
  const Json full = Json::parse(full_text());
  std::vector<std::string> paths;
  key_paths(full, "", paths);
  ASSERT_GT(paths.size(), 80u);  // full.json gives every key
  for (const std::string& p : paths) {
    SCOPED_TRACE(p);
    Json doc = full;
    const Json::json_pointer ptr(p);
    doc.at(ptr.parent_pointer()).erase(ptr.back());
    const auto issues = issues_of(doc.dump());
    bool missing = false;
    for (const auto& i : issues) missing |= (i.pointer == p && i.rule == "required key is missing");
    EXPECT_EQ(missing, schema_requires(schema, full, p)) << describe(issues);
  }
}

}  // namespace
}  // namespace spoutdem::config::test
