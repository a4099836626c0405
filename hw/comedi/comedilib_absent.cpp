// open_comedi_device() of an ipamacs built without comedilib (-DIPAMACS_WITH_COMEDI=OFF): every
// real board is refused with a message that says so; the software board ("double:…") and all
// of the DAQ code above the device interface remain (comedi_device.h).
#include <memory>
#include <string>

#include "hw/comedi/comedilib_device.h"

namespace ipamacs::hw {

std::unique_ptr<ComediDevice> open_comedi_device(const std::string& path) {
  throw ComediError(path, "open",
                    "this ipamacs was built without comedilib (-DIPAMACS_WITH_COMEDI=OFF): "
                    "install libcomedi-dev and rebuild to use a DAQ board, or name the software "
                    "board \"double:ni-6035e\"");
}

}  // namespace ipamacs::hw
