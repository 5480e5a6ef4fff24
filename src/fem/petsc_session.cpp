// PETSc initialisation from an option list.
#include "fem/petsc_session.hpp"

#include "fem/petsc_util.hpp"

namespace softdeca::fem {

PetscSession::PetscSession(const std::vector<std::string>& options) {
  PetscBool initialized = PETSC_FALSE;
  SOFTDECA_PETSC(PetscInitialized(&initialized));
  if (initialized) return;
  // PETSc keeps pointers to argv (PetscGetArgs): keep the strings alive for the process.
  static std::vector<std::string> storage;
  static std::vector<char*> argv_storage;
  storage.assign(1, "softdeca");
  storage.insert(storage.end(), options.begin(), options.end());
  argv_storage.clear();
  for (auto& s : storage) argv_storage.push_back(s.data());
  argv_storage.push_back(nullptr);
  int argc = static_cast<int>(storage.size());
  char** argv = argv_storage.data();
  SOFTDECA_PETSC(PetscInitialize(&argc, &argv, nullptr, nullptr));
  owns_ = true;
}

PetscSession::~PetscSession() {
  if (owns_) (void)PetscFinalize();  // a destructor cannot report it; PETSc has printed the error
}

void set_default_option(const std::string& name, const std::string& value) {
  PetscBool set = PETSC_FALSE;
  SOFTDECA_PETSC(PetscOptionsHasName(nullptr, nullptr, name.c_str(), &set));
  if (!set) SOFTDECA_PETSC(PetscOptionsSetValue(nullptr, name.c_str(), value.empty() ? nullptr : value.c_str()));
}

}  // namespace softdeca::fem
