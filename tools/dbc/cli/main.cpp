// flyshift-dbc: check, bus load, decode and code generation for DBC files.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <system_error>
#include <vector>

#include "flyshift/dbc/bus_load.hpp"
#include "flyshift/dbc/cpp_generator.hpp"
#include "flyshift/dbc/frame_decoder.hpp"
#include "flyshift/dbc/lint.hpp"
#include "flyshift/dbc/parser.hpp"
#include "flyshift/hal/atomic_file.hpp"
#include "flyshift/hal/candump_log.hpp"

namespace {

namespace dbc = flyshift::dbc;

constexpr int kExitOk = 0;
constexpr int kExitFindings = 1;  // the input has errors
constexpr int kExitUsage = 2;     // bad command line or unreadable file

void print_diagnostics(const std::string& file, const std::vector<dbc::Diagnostic>& diagnostics,
                       bool strict) {
  for (const auto& d : diagnostics) {
    dbc::Diagnostic shown = d;
    if (strict && shown.severity == dbc::Severity::warning) shown.severity = dbc::Severity::error;
    std::cerr << dbc::format_diagnostic(file, shown) << '\n';
  }
}

// Parses, printing findings; nullopt-like failure when the file cannot be used.
bool load(const std::string& file, bool strict, dbc::ParseResult& result) {
  if (!std::filesystem::exists(file)) {
    std::cerr << file << ": error: no such file\n";
    return false;
  }
  result = dbc::parse_dbc_file(file, strict ? dbc::ParseMode::strict : dbc::ParseMode::tolerant);
  print_diagnostics(file, result.diagnostics, strict);
  if (!result.ok) {
    std::cerr << file << ": error: the file does not parse" << (strict ? " in strict mode" : "")
              << '\n';
    return false;
  }
  return true;
}

int run_check(const std::string& file, bool strict) {
  dbc::ParseResult parsed;
  if (!load(file, strict, parsed))
    return std::filesystem::exists(file) ? kExitFindings : kExitUsage;
  const auto findings = dbc::lint_database(parsed.database);
  print_diagnostics(file, findings, strict);
  // Tolerant parsing goes on past broken statements, but a check still fails on them.
  std::size_t errors = static_cast<std::size_t>(std::count_if(
      parsed.diagnostics.begin(), parsed.diagnostics.end(),
      [](const dbc::Diagnostic& d) { return d.code == "syntax" || d.code == "lexical"; }));
  std::size_t warnings = 0;
  for (const auto& d : findings) {
    if (d.severity == dbc::Severity::error || (strict && d.severity == dbc::Severity::warning)) {
      ++errors;
    } else if (d.severity == dbc::Severity::warning) {
      ++warnings;
    }
  }
  std::size_t signal_count = 0;
  for (const auto& m : parsed.database.messages)
    signal_count += m.signals.size();
  std::cout << file << ": " << parsed.database.messages.size() << " messages, " << signal_count
            << " signals, " << parsed.database.nodes.size() << " nodes; " << errors << " errors, "
            << warnings << " warnings\n";
  return errors == 0 ? kExitOk : kExitFindings;
}

int run_busload(const std::string& file, double bitrate, bool strict) {
  dbc::ParseResult parsed;
  if (!load(file, strict, parsed))
    return std::filesystem::exists(file) ? kExitFindings : kExitUsage;
  const auto load_result = dbc::compute_bus_load(parsed.database, bitrate);
  std::printf("%-10s %-28s %4s %6s %10s %12s %8s\n", "id", "message", "len", "bits", "cycle_ms",
              "bit/s", "load_%");
  for (const auto& m : load_result.messages) {
    std::array<char, 16> id_text{};
    std::snprintf(id_text.data(), id_text.size(), m.message->is_extended ? "0x%08X" : "0x%03X",
                  m.message->id);
    if (m.cycle_time_ms == 0) {
      std::printf("%-10s %-28s %4u %6u %10s %12s %8s\n", id_text.data(), m.message->name.c_str(),
                  m.message->length_bytes, m.frame_bits, "-", "-", "-");
    } else {
      std::printf("%-10s %-28s %4u %6u %10u %12.1f %8.3f\n", id_text.data(),
                  m.message->name.c_str(), m.message->length_bytes, m.frame_bits, m.cycle_time_ms,
                  m.bits_per_second, m.load_percent);
    }
  }
  std::printf("total: %.1f bit/s of %.0f bit/s = %.2f %% (worst-case bit stuffing)\n",
              load_result.total_bits_per_second, bitrate, load_result.total_percent);
  if (load_result.messages_without_cycle_time > 0) {
    std::printf("note: %u messages without a cycle time are not counted\n",
                load_result.messages_without_cycle_time);
  }
  return kExitOk;
}

// Shortest text that reads back as the same double.
void append_double(std::string& out, double value) {
  std::array<char, 32> buffer{};
  const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  if (error == std::errc{}) out.append(buffer.data(), end);
}

void append_unsigned(std::string& out, std::uint64_t value) {
  std::array<char, 24> buffer{};
  const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  if (error == std::errc{}) out.append(buffer.data(), end);
}

// seconds.microseconds, as candump writes it.
void append_timestamp(std::string& out, std::int64_t timestamp_ns) {
  const std::int64_t seconds = timestamp_ns / 1000000000;
  const std::int64_t microseconds = (timestamp_ns % 1000000000) / 1000;
  std::array<char, 24> buffer{};
  const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), seconds);
  if (error != std::errc{}) return;
  out.append(buffer.data(), end);
  out.push_back('.');
  std::array<char, 6> fraction{'0', '0', '0', '0', '0', '0'};
  std::int64_t rest = microseconds < 0 ? 0 : microseconds;
  for (std::size_t k = fraction.size(); k-- > 0;) {
    fraction[k] = static_cast<char>('0' + rest % 10);
    rest /= 10;
  }
  out.append(fraction.data(), fraction.size());
}

void append_hex_id(std::string& out, std::uint32_t id, bool extended) {
  constexpr std::string_view kDigits = "0123456789ABCDEF";
  const int digits = extended ? 8 : 3;
  for (int k = digits - 1; k >= 0; --k) {
    out.push_back(kDigits[(id >> (4U * static_cast<unsigned>(k))) & 0xFU]);
  }
}

void append_csv_text(std::string& out, std::string_view text) {
  if (text.find_first_of(",\"\n") == std::string_view::npos) {
    out.append(text);
    return;
  }
  out.push_back('"');
  for (const char c : text) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  out.push_back('"');
}

int run_decode(const std::string& file, const std::string& log_path, bool csv, bool strict) {
  dbc::ParseResult parsed;
  if (!load(file, strict, parsed))
    return std::filesystem::exists(file) ? kExitFindings : kExitUsage;
  std::ifstream log(log_path, std::ios::binary);
  if (!log) {
    std::cerr << log_path << ": error: cannot open log file\n";
    return kExitUsage;
  }
  const dbc::FrameDecoder decoder(parsed.database);
  flyshift::hal::CandumpReader reader(log);
  reader.set_error_handler([&](const flyshift::hal::CandumpError& e) {
    std::cerr << log_path << ':' << e.line_number << ':' << e.column << ": warning: " << e.reason
              << '\n';
  });
  std::vector<dbc::DecodedSignal> signals;
  std::string row_prefix;
  std::string out;
  out.reserve(1U << 16U);
  if (csv) out += "timestamp,interface,id,extended,message,signal,raw,physical,unit,label\n";
  flyshift::hal::CandumpRecord record;
  std::uint64_t unknown_frames = 0;
  while (reader.next(record)) {
    const auto& frame = record.frame;
    if (frame.is_error() || frame.is_rtr()) continue;
    const dbc::Message* message = decoder.find(frame.id, frame.is_extended());
    if (message == nullptr) {
      ++unknown_frames;
      if (!csv) {
        out.push_back('(');
        append_timestamp(out, frame.timestamp_ns);
        out += ") ";
        out.append(record.interface);
        out.push_back(' ');
        append_hex_id(out, frame.id, frame.is_extended());
        out += " <unknown>\n";
      }
    } else {
      const std::size_t missing = decoder.decode(*message, frame.payload(), signals);
      if (csv) {
        // The columns before the signal are the same for every row of the frame.
        row_prefix.clear();
        append_timestamp(row_prefix, frame.timestamp_ns);
        row_prefix.push_back(',');
        row_prefix.append(record.interface);
        row_prefix.push_back(',');
        append_hex_id(row_prefix, frame.id, frame.is_extended());
        row_prefix += frame.is_extended() ? ",1," : ",0,";
        row_prefix += message->name;
        row_prefix.push_back(',');
        for (const auto& s : signals) {
          out += row_prefix;
          out += s.signal->name;
          out.push_back(',');
          append_unsigned(out, s.raw_bits);
          out.push_back(',');
          append_double(out, s.physical);
          out.push_back(',');
          append_csv_text(out, s.signal->unit);
          out.push_back(',');
          append_csv_text(out, s.label);
          out.push_back('\n');
        }
      } else {
        out.push_back('(');
        append_timestamp(out, frame.timestamp_ns);
        out += ") ";
        out.append(record.interface);
        out.push_back(' ');
        append_hex_id(out, frame.id, frame.is_extended());
        out.push_back(' ');
        out += message->name;
        out.push_back(':');
        for (const auto& s : signals) {
          out.push_back(' ');
          out += s.signal->name;
          out.push_back('=');
          if (s.label.empty()) {
            append_double(out, s.physical);
            if (!s.signal->unit.empty()) {
              out.push_back(' ');
              out += s.signal->unit;
            }
          } else {
            out += s.label;
          }
        }
        if (missing > 0) out += " (short frame: " + std::to_string(missing) + " signals missing)";
        out.push_back('\n');
      }
    }
    if (out.size() > (1U << 15U)) {
      std::fwrite(out.data(), 1, out.size(), stdout);
      out.clear();
    }
  }
  std::fwrite(out.data(), 1, out.size(), stdout);
  std::fflush(stdout);
  std::cerr << log_path << ": " << reader.frames_read() << " frames, " << unknown_frames
            << " with unknown ids, " << reader.error_count() << " malformed lines";
  // DROPCOUNT lines: the recorder says it lost frames, so the log is not the whole bus.
  if (reader.dropped_frames() > 0) {
    std::cerr << ", " << reader.dropped_frames() << " frames lost by the recorder (DROPCOUNT)";
  }
  std::cerr << '\n';
  if (reader.io_failed()) {
    std::cerr << log_path << ": error: read failed\n";
    return kExitUsage;
  }
  return kExitOk;
}

int run_generate(const std::string& file, const std::string& out_path,
                 const std::string& namespace_name, bool strict) {
  dbc::ParseResult parsed;
  if (!load(file, strict, parsed)) {
    std::cerr << file << ": error: no header written\n";
    return std::filesystem::exists(file) ? kExitFindings : kExitUsage;
  }
  if (strict) {
    const auto findings = dbc::lint_database(parsed.database);
    print_diagnostics(file, findings, strict);
    if (std::any_of(findings.begin(), findings.end(),
                    [](const dbc::Diagnostic& d) { return d.severity != dbc::Severity::note; })) {
      std::cerr << file << ": error: lint findings in strict mode; no header written\n";
      return kExitFindings;
    }
  }
  dbc::GeneratorOptions options;
  options.namespace_name = namespace_name;
  options.source_name = std::filesystem::path(file).filename().string();
  const auto header = dbc::generate_cpp_header(parsed.database, options);
  print_diagnostics(file, header.diagnostics, strict);
  if (!header.ok) {
    std::cerr << file << ": error: cannot generate code; no header written\n";
    return kExitFindings;
  }
  // Written beside the target and renamed, so a failure never leaves a partial header.
  const std::filesystem::path target(out_path);
  std::error_code directory_error;
  if (target.has_parent_path()) {
    std::filesystem::create_directories(target.parent_path(), directory_error);
  }
  flyshift::hal::AtomicFile output;
  std::string error;
  if (!output.open(out_path, error)) {
    std::cerr << "error: " << error << '\n';
    return kExitUsage;
  }
  output.write(header.text);
  if (!output.commit(error)) {
    std::cerr << "error: " << error << '\n';
    return kExitUsage;
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flyshift-dbc: check, bus load, decode and C++ generation for DBC files"};
  app.require_subcommand(1);
  std::string file;
  bool strict = false;

  auto* check = app.add_subcommand("check", "parse and lint a DBC file");
  check->add_option("FILE", file, "DBC file")->required();
  check->add_flag("--strict", strict, "our own files: unknown constructs and warnings are errors");

  double bitrate = 500000.0;
  auto* busload = app.add_subcommand("busload", "worst-case bus load of the cyclic messages");
  busload->add_option("FILE", file, "DBC file")->required();
  busload->add_option("--bitrate", bitrate, "bit rate in bit/s")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            char* end = nullptr;
            const double value = std::strtod(text.c_str(), &end);
            if (end == text.c_str() || *end != '\0' || !std::isfinite(value) || value <= 0.0) {
              return "'" + text + "' is not a positive, finite number of bit/s";
            }
            return {};
          },
          "BIT/S"));
  busload->add_flag("--strict", strict, "parse in strict mode");

  std::string log_path;
  bool csv = false;
  auto* decode = app.add_subcommand("decode", "decode a candump log (-L format) to signals");
  decode->add_option("FILE", file, "DBC file")->required();
  decode->add_option("LOG", log_path, "candump log file")->required();
  decode->add_flag("--csv", csv, "one CSV row per signal instead of one text line per frame");
  decode->add_flag("--strict", strict, "parse in strict mode");

  std::string out_path;
  std::string namespace_name = "flyshift::can";
  auto* generate = app.add_subcommand("generate", "generate the firmware's C++ codec header");
  generate->add_option("FILE", file, "DBC file")->required();
  generate->add_option("--out", out_path, "header to write")->required();
  generate->add_option("--namespace", namespace_name, "C++ namespace of the generated code");
  generate->add_flag("--strict", strict, "strict parse, and lint findings stop generation");

  // CLI11 reads an unknown command as a stray argument; name it instead.
  if (argc > 1 && argv[1][0] != '-') {
    const std::string command = argv[1];
    if (command != "check" && command != "busload" && command != "decode" &&
        command != "generate") {
      std::cerr << "flyshift-dbc: error: unknown command '" << command
                << "' (try: check, busload, decode, generate; --help for more)\n";
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  if (check->parsed()) return run_check(file, strict);
  if (busload->parsed()) return run_busload(file, bitrate, strict);
  if (decode->parsed()) return run_decode(file, log_path, csv, strict);
  if (generate->parsed()) return run_generate(file, out_path, namespace_name, strict);
  return kExitUsage;
}
