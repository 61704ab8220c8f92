// Human-readable run summary on a terminal.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

namespace teleop::record {

// Prints the key figures of a summary.json object and where the outputs are.
void print_summary(std::ostream& out, const nlohmann::json& summary,
                   const std::filesystem::path& run_dir, const std::string& plot_name,
                   const std::string& plot_error = "");

}  // namespace teleop::record
