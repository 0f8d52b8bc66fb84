#pragma once
// For the HDF5 targets: after each input, no HDF5 object may be left open. An id left open on an
// error path keeps the file in HDF5's cache; a later file on the same device and inode (a new
// file in /dev/shm often gets the freed one) is then read with the stale metadata.
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>

namespace timclr::fuzz {

inline void expect_no_open_hdf5_objects() {
  const ssize_t open = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (open > 0) {
    std::fprintf(stderr, "timclr fuzz: %zd HDF5 objects left open after the input\n", open);
    std::abort();
  }
}

}  // namespace timclr::fuzz
