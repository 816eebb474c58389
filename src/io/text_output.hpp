#pragma once
// timeseries.csv and summary.json, written under ".partial" names and renamed at the end.
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "core/types.hpp"

namespace ringflow {

class CsvWriter {
 public:
  ~CsvWriter();
  void open(const std::filesystem::path& final_path, const std::vector<std::string>& columns);
  // Continues a file that an earlier run in `from_dir` wrote (its final or its partial file,
  // the first holding the same header and at least `rows` rows): the header and the first
  // `rows` rows are copied into final_path's partial file and new rows follow. False when
  // neither file holds them (nothing is opened then).
  bool resume(const std::filesystem::path& final_path, const std::filesystem::path& from_dir,
              const std::vector<std::string>& columns, std::size_t rows);
  void row(const std::vector<double>& values);  // printed with %.10g
  void flush();                                 // what was written is on disk (a checkpoint follows)
  void finish();                                // flush, close, rename to the final name
  std::size_t rows() const { return rows_; }

 private:
  std::FILE* file_ = nullptr;
  std::filesystem::path final_, partial_;
  std::size_t columns_ = 0, rows_ = 0;
  std::string line_;  // a row's text (capacity kept)
};

// A small ordered JSON value, enough for summary.json.
class Json {
 public:
  using Object = std::vector<std::pair<std::string, Json>>;
  struct Array {
    std::vector<Json> items;
  };
  Json() : value_(nullptr) {}
  Json(std::nullptr_t) : value_(nullptr) {}
  Json(bool v) : value_(v) {}
  Json(double v) : value_(v) {}
  Json(int v) : value_(static_cast<double>(v)) {}
  Json(long v) : value_(static_cast<double>(v)) {}
  Json(unsigned long v) : value_(static_cast<double>(v)) {}
  Json(const char* v) : value_(std::string(v)) {}
  Json(std::string v) : value_(std::move(v)) {}
  Json(Object v) : value_(std::move(v)) {}
  Json(Array v) : value_(std::move(v)) {}
  static Json object() { return Json(Object{}); }
  static Json array() { return Json(Array{}); }
  Json& push(Json v);  // on an array
  Json& set(const std::string& key, Json v);  // on an object; keeps insertion order
  std::string dump(int indent = 2) const;

 private:
  void dump_to(std::string& out, int indent, int depth) const;
  std::variant<std::nullptr_t, bool, double, std::string, Object, Array> value_;
};

// Writes text to final_path via final_path + ".partial" and a rename.
void write_text_atomically(const std::filesystem::path& final_path, const std::string& text);

}  // namespace ringflow
