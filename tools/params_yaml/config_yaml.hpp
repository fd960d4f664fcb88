#pragma once
/// @file
/// The shipped config/<component>.yaml files, written from the params structs' visit() lists
/// (key, default, range, description declared once), so the files cannot drift from the code.

#include <string>
#include <vector>

namespace pcvpc::tools {

/// The components with a default file config/<name>.yaml: sim, perception, estimator, controller.
const std::vector<std::string>& configComponents();

/// The text of config/<component>.yaml: a header comment, then every key with its built-in
/// default, description and allowed range. Throws std::invalid_argument for an unknown component.
std::string defaultConfigYaml(const std::string& component);

/// The same layout for the params loaded from `path` (every key, the file's value or the
/// default): comparing it with defaultConfigYaml() shows which values a file changes.
/// Throws params::ConfigError when the file does not load.
std::string loadedConfigYaml(const std::string& component, const std::string& path);

}  // namespace pcvpc::tools
