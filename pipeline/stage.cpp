#include "pipeline/stage.hpp"

#include <mpi.h>

#include <chrono>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/log.hpp"
#include "pipeline/version.hpp"
#include "pipeline/vtk_io.hpp"

namespace pulmo {

Stage::Stage(StageInfo info) : info_(std::move(info)), app_(std::make_unique<CLI::App>()) {
  app_->name(info_.name);
  app_->description(info_.purpose);
  app_->set_help_flag();  // our own --help prints the parameters too
  app_->add_flag("-h,--help", "print this help, with every parameter, and exit");
  app_->add_flag("--version", show_version_, "print the version and commit and exit");
  app_->add_flag("--print-parameters", print_parameters_,
                 "print a complete, commented default parameter file and exit");
  // Repeatable so that a case file can override only what it sets over the defaults file
  // (pipeline/stages.mk passes data/defaults/<stage>.<res>.prm, then the case's own file).
  app_->add_option("--prm", prm_files_, "parameter file (.prm) to read; repeat it to read several, later ones override")
      ->type_name("FILE")
      ->take_all();
  app_->add_option("--set", sets_, "override one parameter: subsection/key=value (repeatable)")
      ->type_name("KEY=VALUE")
      ->take_all();
  app_->add_flag("-q,--quiet", quiet_, "print warnings and errors only");
  app_->add_flag("-v,--verbose", verbose_, "print more detail");
}

Stage::~Stage() = default;

CLI::App& Stage::cli() { return *app_; }

void Stage::input(const std::string& flags, std::string& path, const std::string& doc,
                  bool required) {
  auto* opt = app_->add_option(flags, path, doc)->type_name("FILE");
  if (required) opt->required();
  inputs_.emplace_back(&path, doc);
}

void Stage::output(const std::string& flags, std::string& path, const std::string& doc,
                   bool required) {
  auto* opt = app_->add_option(flags, path, doc)->type_name("PATH");
  if (required) opt->required();
}

std::string Stage::help_text() const {
  std::string out = app_->help();
  if (!info_.description.empty()) out += "\n" + info_.description + "\n";
  if (!info_.sample_runs.empty()) out += "\nSample runs:\n" + info_.sample_runs + "\n";
  if (!params_.declarations().empty()) {
    out += "\nParameters (set in a --prm file or with --set path=value):\n";
    for (const auto& d : params_.declarations()) {
      out += fmt::format("  {} = {}{}\n      {}\n", d.path, d.default_value,
                         d.unit.empty() ? "" : " [" + d.unit + "]", d.doc);
    }
  }
  return out;
}

int Stage::parse(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) command_line_ += (i ? " " : "") + std::string(argv[i]);
  // --help, --version and --print-parameters answer without the required paths.
  bool want_help = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    want_help |= a == "-h" || a == "--help";
    show_version_ |= a == "--version";
    print_parameters_ |= a == "--print-parameters";
  }
  if (want_help) {
    if (log::is_root()) std::cout << help_text();
    return exit_success;
  }
  if (!show_version_ && !print_parameters_) {
    try {
      app_->parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      throw InputError(fmt::format("command line: {} (see --help)", e.what()));
    }
  }
  log::set_level(quiet_ ? log::Level::quiet : verbose_ ? log::Level::verbose : log::Level::info);
  if (show_version_) {
    if (log::is_root()) std::cout << info_.name << " " << version() << " (" << git_commit() << ")\n";
    return exit_success;
  }
  if (print_parameters_) {
    if (log::is_root())
      std::cout << params_.to_prm(info_.name + " " + version() + ": default parameters.\n" +
                                      info_.purpose, true);
    return exit_success;
  }
  for (const auto& file : prm_files_) {
    require_readable_file(file, "parameter file");
    params_.read_file(file);
    extra_inputs_.push_back(file);
  }
  for (const auto& s : sets_) params_.set_assignment(s, "--set " + s);
  for (const auto& [path, doc] : inputs_)
    if (!path->empty()) require_readable_file(*path, "input");
  return -1;
}

int exit_code_for(const std::exception& e) {
  if (dynamic_cast<const InputError*>(&e)) return exit_input_error;
  if (dynamic_cast<const NumericalError*>(&e)) return exit_numerical_error;
  return exit_internal_error;
}

int Stage::run(int argc, char** argv, const std::function<int()>& body) {
  log::set_stage(info_.name);
  silence_vtk_output();
  int code = exit_success;
  try {
    code = parse(argc, argv);
    if (code < 0) code = body();
  } catch (const std::exception& e) {
    code = exit_code_for(e);
    const char* kind = code == exit_input_error       ? "error"
                       : code == exit_numerical_error ? "numerical failure"
                                                      : "internal error";
    int initialised = 0, finalised = 0, size = 1;
    MPI_Initialized(&initialised);
    MPI_Finalized(&finalised);
    if (initialised && !finalised) MPI_Comm_size(MPI_COMM_WORLD, &size);
    // Most input checks fail on every rank at once: rank 0 speaks first and its MPI_Abort
    // ends the others before their grace period is over, so the user reads one sentence.
    // An error only another rank saw is still printed, a moment later.
    if (size > 1 && !log::is_root()) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    log::write_error(fmt::format("{}: {}: {}", info_.name, kind, e.what()));
    // An error seen by one rank must not leave the others waiting in a collective.
    if (size > 1) MPI_Abort(MPI_COMM_WORLD, code);
  }
  return code;
}

std::string Stage::used_prm() const {
  return params_.to_prm(info_.name + " " + version() + " (" + git_commit() +
                        "): the parameters this output was made with.\nCommand: " +
                        command_line_);
}

Provenance Stage::provenance() const {
  Provenance p;
  p.stage = info_.name;
  p.command_line = command_line_;
  p.used_prm = used_prm();
  for (const auto& [path, doc] : inputs_)
    if (!path->empty()) p.inputs.push_back(*path);
  for (const auto& f : extra_inputs_) p.inputs.push_back(f);
  p.extra = facts_;
  for (const auto& c : params_.changes_from_defaults())
    p.changed.push_back({{"key", c.path}, {"value", c.value}, {"default", c.default_value}, {"from", c.from}});
  return p;
}

void Stage::write_provenance(const std::string& output) const {
  pulmo::write_provenance(output, provenance());
}

}  // namespace pulmo
