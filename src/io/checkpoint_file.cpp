#include "io/checkpoint_file.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstdio>
#include <system_error>

namespace ringflow {

namespace {

constexpr const char* kFormat = "ringflow checkpoint 1";

struct Handle {  // closes an HDF5 object on every path out
  hid_t id;
  herr_t (*close)(hid_t);
  ~Handle() {
    if (id >= 0) close(id);
  }
};

template <class T>
hid_t native_type();
template <> hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <> hid_t native_type<std::int64_t>() { return H5T_NATIVE_INT64; }
template <> hid_t native_type<std::uint32_t>() { return H5T_NATIVE_UINT32; }
template <> hid_t native_type<std::int32_t>() { return H5T_NATIVE_INT32; }
template <> hid_t native_type<std::uint8_t>() { return H5T_NATIVE_UINT8; }

void fail(const std::filesystem::path& path, const std::string& what) {
  throw CheckpointError(path.string() + ": " + what);
}

void write_array(hid_t file, hid_t lcpl, const std::filesystem::path& path, const std::string& name, hid_t type,
                 const void* data, std::size_t count, bool text) {
  const hsize_t dims[1] = {static_cast<hsize_t>(count)};
  Handle space{H5Screate_simple(1, dims, nullptr), H5Sclose};
  const std::string full = "/state/" + name;
  Handle set{H5Dcreate2(file, full.c_str(), type, space.id, lcpl, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
  if (set.id < 0) fail(path, "cannot create the entry " + name);
  if (count > 0 && H5Dwrite(set.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) fail(path, "cannot write " + name);
  if (text) {
    Handle attr_space{H5Screate(H5S_SCALAR), H5Sclose};
    Handle attr{H5Acreate2(set.id, "text", H5T_NATIVE_INT, attr_space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
    const int one = 1;
    if (attr.id < 0 || H5Awrite(attr.id, H5T_NATIVE_INT, &one) < 0) fail(path, "cannot mark " + name + " as text");
  }
}

void sync_path(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

template <class T>
std::vector<T> read_values(hid_t set, std::size_t count) {
  std::vector<T> out(count);
  if (count > 0 && H5Dread(set, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw CheckpointError("read failed");
  return out;
}

struct VisitContext {
  StateArchive* archive;
  std::string error;
};

herr_t visit_entry(hid_t root, const char* name, const H5O_info_t* info, void* data) {
  auto* context = static_cast<VisitContext*>(data);
  if (info->type != H5O_TYPE_DATASET) return 0;
  try {
    Handle set{H5Dopen2(root, name, H5P_DEFAULT), H5Dclose};
    Handle space{H5Dget_space(set.id), H5Sclose};
    Handle type{H5Dget_type(set.id), H5Tclose};
    if (set.id < 0 || space.id < 0 || type.id < 0) throw CheckpointError("cannot open");
    hsize_t dims[1] = {0};
    if (H5Sget_simple_extent_ndims(space.id) != 1) throw CheckpointError("not one-dimensional");
    H5Sget_simple_extent_dims(space.id, dims, nullptr);
    const auto count = static_cast<std::size_t>(dims[0]);
    const H5T_class_t cls = H5Tget_class(type.id);
    const std::size_t size = H5Tget_size(type.id);
    const bool is_signed = cls == H5T_INTEGER && H5Tget_sign(type.id) == H5T_SGN_2;
    StateArchive::Entry entry;
    if (cls == H5T_FLOAT && size == 8) entry = read_values<double>(set.id, count);
    else if (cls == H5T_INTEGER && size == 8 && is_signed) entry = read_values<std::int64_t>(set.id, count);
    else if (cls == H5T_INTEGER && size == 4 && is_signed) entry = read_values<std::int32_t>(set.id, count);
    else if (cls == H5T_INTEGER && size == 4) entry = read_values<std::uint32_t>(set.id, count);
    else if (cls == H5T_INTEGER && size == 1 && !is_signed) {
      auto bytes = read_values<std::uint8_t>(set.id, count);
      if (H5Aexists(set.id, "text") > 0) entry = std::string(bytes.begin(), bytes.end());
      else entry = std::move(bytes);
    } else {
      throw CheckpointError("unexpected type");
    }
    context->archive->put_entry(name, std::move(entry));
  } catch (const std::exception& e) {
    context->error = std::string("entry ") + name + ": " + e.what();
    return -1;
  }
  return 0;
}

}  // namespace

void write_checkpoint(const std::filesystem::path& path, const StateArchive& archive) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::filesystem::path partial = path.string() + ".partial";
  {
    Handle file{H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose};
    if (file.id < 0) fail(partial, "cannot create");
    Handle lcpl{H5Pcreate(H5P_LINK_CREATE), H5Pclose};
    H5Pset_create_intermediate_group(lcpl.id, 1);
    const std::string format = kFormat;
    write_array(file.id, lcpl.id, partial, "format", H5T_NATIVE_UINT8, format.data(), format.size(), true);
    for (const auto& item : archive.entries()) {
      const std::string& name = item.first;  // (a structured binding cannot be captured before C++20 in clang 14)
      std::visit([&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::string>)
          write_array(file.id, lcpl.id, partial, name, H5T_NATIVE_UINT8, v.data(), v.size(), true);
        else
          write_array(file.id, lcpl.id, partial, name, native_type<typename T::value_type>(), v.data(), v.size(), false);
      }, item.second);
    }
    if (H5Fflush(file.id, H5F_SCOPE_GLOBAL) < 0) fail(partial, "cannot flush");
  }
  sync_path(partial, O_RDONLY);  // the data on disk before the name says it is complete
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec) fail(path, "cannot rename " + partial.string() + ": " + ec.message());
  sync_path(path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path(), O_RDONLY | O_DIRECTORY);
}

StateArchive read_checkpoint(const std::filesystem::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "no checkpoint here (a run writes checkpoint.h5 into its output folder)");
  if (H5Fis_hdf5(path.c_str()) <= 0) fail(path, "not an HDF5 file");
  Handle file{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  if (file.id < 0) fail(path, "cannot open (truncated or damaged)");
  if (H5Lexists(file.id, "/state", H5P_DEFAULT) <= 0) fail(path, "not a ringflow checkpoint (no /state group)");
  Handle root{H5Gopen2(file.id, "/state", H5P_DEFAULT), H5Gclose};
  StateArchive archive;
  VisitContext context{&archive, {}};
  if (H5Ovisit2(root.id, H5_INDEX_NAME, H5_ITER_INC, visit_entry, &context, H5O_INFO_BASIC) < 0)
    fail(path, context.error.empty() ? "cannot read" : context.error);
  if (!archive.has("format") || archive.text("format") != kFormat)
    fail(path, "not a ringflow checkpoint of this version (format entry missing or different)");
  return archive;
}

}  // namespace ringflow
