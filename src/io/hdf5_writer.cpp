#include "io/hdf5_writer.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace ringflow {

namespace {
void check(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error("HDF5: " + what + " failed");
}
hid_t check_id(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5: " + what + " failed");
  return id;
}

void write_string_attr(hid_t loc, const char* name, const std::string& value) {
  hid_t type = check_id(H5Tcopy(H5T_C_S1), "string type");
  check(H5Tset_size(type, std::max<std::size_t>(1, value.size())), "string size");
  check(H5Tset_strpad(type, H5T_STR_NULLTERM), "string pad");
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attr = check_id(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT), std::string("attribute ") + name);
  check(H5Awrite(attr, type, value.empty() ? "" : value.c_str()), std::string("attribute ") + name);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

template <class T>
void write_scalar_attr(hid_t loc, const char* name, hid_t type, T value) {
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attr = check_id(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT), std::string("attribute ") + name);
  check(H5Awrite(attr, type, &value), std::string("attribute ") + name);
  H5Aclose(attr);
  H5Sclose(space);
}

void write_dataset(hid_t group, const char* name, hid_t type, const void* data, hsize_t rows, hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  hid_t space = H5Screate_simple(cols > 0 ? 2 : 1, dims, nullptr);
  hid_t set = check_id(H5Dcreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                       std::string("dataset ") + name);
  if (rows > 0) check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), std::string("writing ") + name);
  H5Dclose(set);
  H5Sclose(space);
}

std::string read_string_attr(hid_t loc, const char* name) {
  if (H5Aexists(loc, name) <= 0) return {};
  hid_t attr = H5Aopen(loc, name, H5P_DEFAULT);
  hid_t type = H5Aget_type(attr);
  std::string out;
  if (H5Tis_variable_str(type) > 0) {
    char* s = nullptr;
    hid_t mem = H5Tcopy(H5T_C_S1);
    H5Tset_size(mem, H5T_VARIABLE);
    if (H5Aread(attr, mem, &s) >= 0 && s) out = s;
    H5free_memory(s);
    H5Tclose(mem);
  } else {
    const std::size_t size = H5Tget_size(type);
    std::string buf(size + 1, '\0');
    hid_t mem = H5Tcopy(H5T_C_S1);
    H5Tset_size(mem, size + 1);
    H5Tset_strpad(mem, H5T_STR_NULLTERM);
    H5Aread(attr, mem, buf.data());
    out = buf.c_str();
    H5Tclose(mem);
  }
  H5Tclose(type);
  H5Aclose(attr);
  return out;
}

template <class T>
T read_scalar_attr(hid_t loc, const char* name, hid_t mem_type) {
  T value{};
  if (H5Aexists(loc, name) <= 0) return value;
  hid_t attr = H5Aopen(loc, name, H5P_DEFAULT);
  H5Aread(attr, mem_type, &value);
  H5Aclose(attr);
  return value;
}

template <class T>
std::vector<T> read_dataset(hid_t group, const char* name, hid_t mem_type, std::size_t& rows) {
  hid_t set = H5Dopen2(group, name, H5P_DEFAULT);
  if (set < 0) throw std::runtime_error(std::string("missing dataset ") + name);
  hid_t space = H5Dget_space(set);
  hsize_t dims[2] = {0, 1};
  const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
  rows = dims[0];
  const std::size_t total = rank == 2 ? dims[0] * dims[1] : dims[0];
  std::vector<T> data(total);
  if (total > 0) H5Dread(set, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Sclose(space);
  H5Dclose(set);
  return data;
}
}  // namespace

ParticleWriter::~ParticleWriter() {
  if (file_ >= 0) H5Fclose(static_cast<hid_t>(file_));
}

void ParticleWriter::open(const std::filesystem::path& dir, const std::string& stem, const FileAttributes& attrs) {
  dir_ = dir;
  stem_ = stem;
  frames_.clear();
  const auto partial = dir / (stem + ".h5.partial");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported by exceptions
  hid_t f = H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot create " + partial.string());
  file_ = f;
  write_string_attr(f, "method", attrs.method);
  write_scalar_attr(f, "dimension", H5T_NATIVE_INT, attrs.dimension);
  write_scalar_attr(f, "spacing", H5T_NATIVE_DOUBLE, attrs.spacing);
  write_string_attr(f, "scene", attrs.scene);
  write_string_attr(f, "version", attrs.version);
  hid_t g = check_id(H5Gcreate2(f, "frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "group /frames");
  H5Gclose(g);
}

bool ParticleWriter::resume(const std::filesystem::path& dir, const std::filesystem::path& from_dir,
                            const std::string& stem, const FileAttributes& attrs, std::size_t frames, long last_step) {
  const auto partial = dir / (stem + ".h5.partial");
  for (const auto& source : {from_dir / (stem + ".h5"), from_dir / (stem + ".h5.partial")}) {
    ParticleFile old;
    try {
      old = read_particle_file(source, false);
    } catch (const std::exception&) {
      continue;  // missing, or cut by a kill while a frame was written
    }
    if (old.frames.size() < frames || (frames > 0 && old.frames[frames - 1].step != last_step)) continue;
    // Cut back in a copy that replaces the partial file in one rename: the source may be the
    // partial file itself (a kill -9 left it), and a kill while frames are removed must leave it
    // whole for the next restart.
    const auto fresh = dir / (stem + ".h5.partial.new");
    std::filesystem::copy_file(source, fresh, std::filesystem::copy_options::overwrite_existing);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    hid_t f = H5Fopen(fresh.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0) throw std::runtime_error("cannot reopen " + fresh.string());
    file_ = f;
    dir_ = dir;
    stem_ = stem;
    frames_.clear();
    for (std::size_t k = 0; k < old.frames.size(); ++k) {
      const std::string group = "/frames/" + old.frames[k].group;
      if (k < frames) frames_.push_back({group, old.frames[k].time, old.frames[k].size()});
      else check(H5Ldelete(f, group.c_str(), H5P_DEFAULT), "removing " + group);
    }
    if (H5Aexists(f, "scene") > 0) check(H5Adelete(f, "scene"), "replacing the scene attribute");
    write_string_attr(f, "scene", attrs.scene);
    H5Fclose(f);
    file_ = -1;
    std::filesystem::rename(fresh, partial);
    f = H5Fopen(partial.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0) throw std::runtime_error("cannot reopen " + partial.string());
    file_ = f;
    return true;
  }
  return false;
}

void ParticleWriter::write_frame(const ParticleSet& ps, Real time, long step) {
  if (file_ < 0) throw std::logic_error("ParticleWriter: not open");
  const std::size_t n = ps.size();
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0u);
  std::sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) { return ps.id[a] < ps.id[b]; });
  buf3_.resize(3 * n);
  buf1_.resize(n);
  kind_buf_.resize(n);
  id_buf_.resize(n);
  body_buf_.resize(n);

  char name[32];
  std::snprintf(name, sizeof name, "%06zu", frames_.size());
  const std::string group_path = std::string("/frames/") + name;
  hid_t g = check_id(H5Gcreate2(static_cast<hid_t>(file_), group_path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     "group " + group_path);
  write_scalar_attr(g, "time", H5T_NATIVE_DOUBLE, time);
  write_scalar_attr(g, "step", H5T_NATIVE_LONG, step);

  for (std::size_t k = 0; k < n; ++k) {
    const auto i = order_[k];
    buf3_[3 * k] = ps.x[i];
    buf3_[3 * k + 1] = ps.y[i];
    buf3_[3 * k + 2] = ps.z[i];
  }
  write_dataset(g, "position", H5T_NATIVE_DOUBLE, buf3_.data(), n, 3);
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = order_[k];
    buf3_[3 * k] = ps.vx[i];
    buf3_[3 * k + 1] = ps.vy[i];
    buf3_[3 * k + 2] = ps.vz[i];
  }
  write_dataset(g, "velocity", H5T_NATIVE_DOUBLE, buf3_.data(), n, 3);
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = order_[k];
    buf1_[k] = ps.p[i];
    kind_buf_[k] = ps.kind[i];
    id_buf_[k] = ps.id[i];
    body_buf_[k] = ps.body[i];
  }
  write_dataset(g, "pressure", H5T_NATIVE_DOUBLE, buf1_.data(), n, 0);
  write_dataset(g, "kind", H5T_NATIVE_UINT8, kind_buf_.data(), n, 0);
  write_dataset(g, "id", H5T_NATIVE_UINT32, id_buf_.data(), n, 0);
  write_dataset(g, "body", H5T_NATIVE_INT32, body_buf_.data(), n, 0);
  H5Gclose(g);
  H5Fflush(static_cast<hid_t>(file_), H5F_SCOPE_GLOBAL);
  frames_.push_back({group_path, time, n});
}

void ParticleWriter::write_xdmf(const std::filesystem::path& path) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot create " + path.string());
  const std::string h5 = stem_ + ".h5";
  out << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      << "<Xdmf Version=\"3.0\">\n <Domain>\n"
      << "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  out << std::setprecision(10);
  for (const auto& f : frames_) {
    const std::string n = std::to_string(f.count);
    out << "   <Grid Name=\"" << f.group.substr(8) << "\" GridType=\"Uniform\">\n"
        << "    <Time Value=\"" << f.time << "\"/>\n"
        << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\"/>\n"
        << "    <Geometry GeometryType=\"XYZ\">\n"
        << "     <DataItem Dimensions=\"" << n << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5 << ":"
        << f.group << "/position</DataItem>\n    </Geometry>\n";
    auto attribute = [&](const char* name, const char* center_type, const char* dims, const char* type, int precision) {
      out << "    <Attribute Name=\"" << name << "\" AttributeType=\"" << center_type << "\" Center=\"Node\">\n"
          << "     <DataItem Dimensions=\"" << dims << "\" NumberType=\"" << type << "\" Precision=\"" << precision
          << "\" Format=\"HDF\">" << h5 << ":" << f.group << "/" << name << "</DataItem>\n    </Attribute>\n";
    };
    const std::string v3 = n + " 3";
    attribute("velocity", "Vector", v3.c_str(), "Float", 8);
    attribute("pressure", "Scalar", n.c_str(), "Float", 8);
    attribute("kind", "Scalar", n.c_str(), "UChar", 1);
    attribute("id", "Scalar", n.c_str(), "UInt", 4);
    attribute("body", "Scalar", n.c_str(), "Int", 4);
    out << "   </Grid>\n";
  }
  out << "  </Grid>\n </Domain>\n</Xdmf>\n";
  if (!out) throw std::runtime_error("writing " + path.string() + " failed");
}

void ParticleWriter::finish() {
  if (file_ < 0) return;
  H5Fclose(static_cast<hid_t>(file_));
  file_ = -1;
  const auto xdmf_partial = dir_ / (stem_ + ".xdmf.partial");
  write_xdmf(xdmf_partial);
  std::filesystem::rename(dir_ / (stem_ + ".h5.partial"), dir_ / (stem_ + ".h5"));
  std::filesystem::rename(xdmf_partial, dir_ / (stem_ + ".xdmf"));
}

ParticleFile read_particle_file(const std::filesystem::path& path, bool data) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error(path.string() + ": cannot open as HDF5");
  ParticleFile out;
  try {
    out.method = read_string_attr(f, "method");
    out.scene = read_string_attr(f, "scene");
    out.version = read_string_attr(f, "version");
    out.dimension = read_scalar_attr<int>(f, "dimension", H5T_NATIVE_INT);
    out.spacing = read_scalar_attr<double>(f, "spacing", H5T_NATIVE_DOUBLE);
    hid_t frames = H5Gopen2(f, "frames", H5P_DEFAULT);
    if (frames < 0) throw std::runtime_error(path.string() + ": no /frames group (not a ringflow particle file)");
    H5G_info_t info;
    H5Gget_info(frames, &info);
    for (hsize_t k = 0; k < info.nlinks; ++k) {
      char name[64];
      H5Lget_name_by_idx(frames, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT);
      hid_t g = H5Gopen2(frames, name, H5P_DEFAULT);
      FrameData fd;
      fd.group = name;
      fd.time = read_scalar_attr<double>(g, "time", H5T_NATIVE_DOUBLE);
      fd.step = read_scalar_attr<long>(g, "step", H5T_NATIVE_LONG);
      std::size_t rows = 0;
      if (data) {
        fd.position = read_dataset<Real>(g, "position", H5T_NATIVE_DOUBLE, rows);
        fd.velocity = read_dataset<Real>(g, "velocity", H5T_NATIVE_DOUBLE, rows);
        fd.pressure = read_dataset<Real>(g, "pressure", H5T_NATIVE_DOUBLE, rows);
        fd.body = read_dataset<std::int32_t>(g, "body", H5T_NATIVE_INT32, rows);
      }
      fd.kind = read_dataset<std::uint8_t>(g, "kind", H5T_NATIVE_UINT8, rows);
      fd.id = read_dataset<std::uint32_t>(g, "id", H5T_NATIVE_UINT32, rows);
      H5Gclose(g);
      out.frames.push_back(std::move(fd));
    }
    H5Gclose(frames);
  } catch (...) {
    H5Fclose(f);
    throw;
  }
  H5Fclose(f);
  return out;
}

}  // namespace ringflow
