// PETSc initialisation from an option list.
#include "fem/petsc_session.hpp"

#include <petscsys.h>

#include <stdexcept>

namespace softdeca::fem {

PetscSession::PetscSession(const std::vector<std::string>& options) {
  PetscBool initialized = PETSC_FALSE;
  PetscInitialized(&initialized);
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
  if (PetscInitialize(&argc, &argv, nullptr, nullptr) != 0) throw std::runtime_error("PetscInitialize failed");
  owns_ = true;
}

PetscSession::~PetscSession() {
  if (owns_) PetscFinalize();
}

void set_default_option(const std::string& name, const std::string& value) {
  PetscBool set = PETSC_FALSE;
  PetscOptionsHasName(nullptr, nullptr, name.c_str(), &set);
  if (!set) PetscOptionsSetValue(nullptr, name.c_str(), value.empty() ? nullptr : value.c_str());
}

}  // namespace softdeca::fem
