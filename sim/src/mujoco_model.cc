#include "bacsim/sim/mujoco_model.h"

#include <mujoco/mujoco.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace bacsim::sim {

void MujocoModel::ModelDeleter::operator()(mjModel* m) const { mj_deleteModel(m); }
void MujocoModel::DataDeleter::operator()(mjData* d) const { mj_deleteData(d); }

MujocoModel::MujocoModel(mjModel* m, const std::string& who) : model_(m) {
  data_.reset(mj_makeData(m));
  if (!data_) throw std::runtime_error("MuJoCo could not allocate mjData for " + who);
}

MujocoModel MujocoModel::FromXmlString(const std::string& xml, const std::string& name) {
  // mjVFS holds 2000 file names of 1000 chars: keep it off the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(xml.size())) != 0) {
    mj_deleteVFS(vfs.get());
    throw std::runtime_error("MuJoCo virtual file system rejected '" + name + "'");
  }
  const int index = mj_findFileVFS(vfs.get(), name.c_str());
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML(name.c_str(), vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error("MuJoCo could not compile model '" + name + "': " + error);
  return MujocoModel(m, name);
}

MujocoModel MujocoModel::FromFile(const std::string& path, const std::map<std::string, std::string>& assets) {
  // MuJoCo opens the file itself: only a regular file, so that its read cannot block.
  {
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st))
      throw std::runtime_error("MuJoCo model file '" + path + "' does not exist or cannot be read");
    if (!std::filesystem::is_regular_file(st))
      throw std::runtime_error("MuJoCo model file '" + path + "': not a regular file");
  }
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  for (const auto& [name, bytes] : assets) {
    if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(bytes.size())) != 0) {
      mj_deleteVFS(vfs.get());
      throw std::runtime_error("MuJoCo virtual file system rejected '" + name + "' for " + path);
    }
    std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), name.c_str())], bytes.data(), bytes.size());
  }
  char error[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), assets.empty() ? nullptr : vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error("MuJoCo could not load model file '" + path + "': " + error);
  return MujocoModel(m, path);
}

int MujocoModel::Id(int type, const std::string& name) const {
  const int id = mj_name2id(model_.get(), type, name.c_str());
  if (id < 0) {
    throw std::invalid_argument("MuJoCo model has no " +
                                std::string(mju_type2Str(type) ? mju_type2Str(type) : "element") + " named '" + name +
                                "'");
  }
  return id;
}

void MujocoModel::Reset() { mj_resetData(model_.get(), data_.get()); }

}  // namespace bacsim::sim
