#include "io/text_output.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace ringflow {

CsvWriter::~CsvWriter() {
  if (file_) std::fclose(file_);
}

void CsvWriter::open(const std::filesystem::path& final_path, const std::vector<std::string>& columns) {
  final_ = final_path;
  partial_ = final_path;
  partial_ += ".partial";
  file_ = std::fopen(partial_.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot create " + partial_.string());
  columns_ = columns.size();
  for (std::size_t c = 0; c < columns.size(); ++c) std::fprintf(file_, "%s%s", c ? "," : "", columns[c].c_str());
  std::fputc('\n', file_);
  rows_ = 0;
}

bool CsvWriter::resume(const std::filesystem::path& final_path, const std::filesystem::path& from_dir,
                       const std::vector<std::string>& columns, std::size_t rows) {
  std::string header;
  for (std::size_t c = 0; c < columns.size(); ++c) header += (c ? "," : "") + columns[c];
  const auto name = final_path.filename().string();
  for (const auto& source : {from_dir / name, from_dir / (name + ".partial")}) {
    std::ifstream in(source);
    std::string line;
    if (!in || !std::getline(in, line) || line != header) continue;
    std::string kept = line + "\n";
    std::size_t count = 0;
    while (count < rows && std::getline(in, line) && !in.eof()) {  // a last line without '\n' was cut
      kept += line + "\n";
      ++count;
    }
    if (count < rows) continue;
    in.close();
    final_ = final_path;
    partial_ = final_path;
    partial_ += ".partial";
    // The source may be this very partial file (a kill -9 left it): the kept rows go to a new
    // file that replaces it in one rename, so a kill now leaves the old one whole.
    std::filesystem::path fresh = partial_;
    fresh += ".new";
    std::FILE* out = std::fopen(fresh.c_str(), "w");
    if (!out) throw std::runtime_error("cannot create " + fresh.string());
    const bool written = std::fwrite(kept.data(), 1, kept.size(), out) == kept.size();
    if (std::fclose(out) != 0 || !written) throw std::runtime_error("cannot write " + fresh.string());
    std::filesystem::rename(fresh, partial_);
    file_ = std::fopen(partial_.c_str(), "a");
    if (!file_) throw std::runtime_error("cannot open " + partial_.string());
    columns_ = columns.size();
    rows_ = rows;
    return true;
  }
  return false;
}

void CsvWriter::row(const std::vector<double>& values) {
  if (!file_) return;
  // std::to_chars gives printf's "%.10g" text (its specification) several times faster: one row a
  // step in a run of thousands of short steps.
  line_.clear();
  char cell[40];
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (c) line_.push_back(',');
    const auto end = std::to_chars(cell, cell + sizeof cell, values[c], std::chars_format::general, 10).ptr;
    line_.append(cell, end);
  }
  line_.push_back('\n');
  std::fwrite(line_.data(), 1, line_.size(), file_);
  ++rows_;
}

void CsvWriter::flush() {
  if (file_) std::fflush(file_);
}

void CsvWriter::finish() {
  if (!file_) return;
  std::fclose(file_);
  file_ = nullptr;
  std::filesystem::rename(partial_, final_);
}

Json& Json::set(const std::string& key, Json v) {
  auto* obj = std::get_if<Object>(&value_);
  if (!obj) throw std::logic_error("Json::set on a non-object");
  for (auto& [k, existing] : *obj)
    if (k == key) {
      existing = std::move(v);
      return *this;
    }
  obj->emplace_back(key, std::move(v));
  return *this;
}

namespace {
void escape(std::string& out, const std::string& s) {
  out += '"';
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}
}  // namespace

void Json::dump_to(std::string& out, int indent, int depth) const {
  const std::string pad(static_cast<std::size_t>(indent * (depth + 1)), ' ');
  const std::string pad_end(static_cast<std::size_t>(indent * depth), ' ');
  if (std::holds_alternative<std::nullptr_t>(value_)) {
    out += "null";
  } else if (const bool* b = std::get_if<bool>(&value_)) {
    out += *b ? "true" : "false";
  } else if (const double* d = std::get_if<double>(&value_)) {
    if (!std::isfinite(*d)) {
      out += "null";
    } else if (*d == std::floor(*d) && std::fabs(*d) < 1e15) {
      out += std::to_string(static_cast<long long>(*d));
    } else {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.8g", *d);
      out += buf;
    }
  } else if (const std::string* s = std::get_if<std::string>(&value_)) {
    escape(out, *s);
  } else if (const Array* a = std::get_if<Array>(&value_)) {
    out += "[";
    for (std::size_t k = 0; k < a->items.size(); ++k) {
      if (k) out += ", ";
      a->items[k].dump_to(out, indent, depth + 1);
    }
    out += "]";
  } else {
    const auto& obj = std::get<Object>(value_);
    if (obj.empty()) {
      out += "{}";
      return;
    }
    out += "{\n";
    for (std::size_t k = 0; k < obj.size(); ++k) {
      out += pad;
      escape(out, obj[k].first);
      out += ": ";
      obj[k].second.dump_to(out, indent, depth + 1);
      out += k + 1 < obj.size() ? ",\n" : "\n";
    }
    out += pad_end + "}";
  }
}

Json& Json::push(Json v) {
  std::get<Array>(value_).items.push_back(std::move(v));
  return *this;
}

std::string Json::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  out += '\n';
  return out;
}

void write_text_atomically(const std::filesystem::path& final_path, const std::string& text) {
  auto partial = final_path;
  partial += ".partial";
  {
    std::ofstream out(partial, std::ios::binary);
    if (!out) throw std::runtime_error("cannot create " + partial.string());
    out << text;
    if (!out) throw std::runtime_error("writing " + partial.string() + " failed");
  }
  std::filesystem::rename(partial, final_path);
}

}  // namespace ringflow
