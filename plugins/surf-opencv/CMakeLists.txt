# OpenCV's own SURF, for comparison with bearnav's. Built only when the OpenCV found at configure
# time ships the contrib module xfeatures2d (Debian's does not); whether that build enabled the
# non-free algorithms is only known when SURF is created, so the factory reports it then.
if(BEARNAV_HAVE_XFEATURES2D AND TARGET opencv_xfeatures2d)
  bearnav_add_plugin(NAME surf-opencv SOURCES surf_opencv_plugin.cpp LIBRARIES opencv_xfeatures2d)
endif()
