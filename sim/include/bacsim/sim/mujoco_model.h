// RAII ownership of a MuJoCo model and its data. The header needs no MuJoCo include (the types are
// only declared), so targets that do not link MuJoCo can still see the interface.
#pragma once

#include <map>
#include <memory>
#include <string>

typedef struct mjModel_ mjModel;
typedef struct mjData_ mjData;

namespace bacsim::sim {

class MujocoModel {
 public:
  // Compiles MJCF text; `name` is the file name MuJoCo reports in its messages. File references in
  // the text (textures) are read from disk: give them absolute paths. Throws std::runtime_error
  // with MuJoCo's own error text when the model does not compile.
  static MujocoModel FromXmlString(const std::string& xml, const std::string& name = "model.xml");
  // Loads an MJCF file. `assets` (file name -> bytes) are served in place of the files of those
  // names the model refers to (MuJoCo's virtual file system matches names without their folder).
  // Throws std::runtime_error naming the path, with MuJoCo's error text.
  static MujocoModel FromFile(const std::string& path, const std::map<std::string, std::string>& assets = {});

  mjModel* model() const { return model_.get(); }
  mjData* data() const { return data_.get(); }

  // Id of a named element (type is an mjtObj), throws std::invalid_argument naming it if absent.
  int Id(int type, const std::string& name) const;

  // Clears the data to the model's reference state (mj_resetData).
  void Reset();

 private:
  struct ModelDeleter {
    void operator()(mjModel* m) const;
  };
  struct DataDeleter {
    void operator()(mjData* d) const;
  };
  MujocoModel(mjModel* m, const std::string& who);

  std::unique_ptr<mjModel, ModelDeleter> model_;
  std::unique_ptr<mjData, DataDeleter> data_;
};

}  // namespace bacsim::sim
