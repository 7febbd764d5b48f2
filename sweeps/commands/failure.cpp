#include <H5Cpp.h>

#include <new>

#include "commands.hpp"

namespace tether::commands {

Failure current_failure() {
  try {
    throw;
  } catch (const CaseError& e) {
    return {2, e.what()};
  } catch (const cli::UsageError& e) {
    return {2, e.what()};
  } catch (const OutputError& e) {
    return {2, e.what()};
  } catch (const H5::Exception& e) {  // not a std::exception in HDF5 1.10
    return {1, describe_hdf5_failure(e)};
  } catch (const std::bad_alloc&) {
    return {1, "out of memory"};
  } catch (const std::exception& e) {  // WriteError, filesystem_error, CheckpointError, ...
    return {1, e.what()};
  } catch (...) {
    return {1, "unexpected error"};
  }
}

}  // namespace tether::commands
