# libinput record
# Written for posebridge's examples: two fingers pinch together on a
# 300 x 200 mm touchscreen (10 units per mm), in the layout of libinput's
# tools/libinput-record.c. Replay: posebridge replay examples/two-finger-pinch.yml
version: 1
ndevices: 1
libinput:
  version: "1.22.1"
  git: "unknown"
system:
  os: "debian:12"
  kernel: "6.1.0-18-amd64"
  dmi: "dmi:unknown"
devices:
- node: /dev/input/event5
  evdev:
    # Name: posebridge example touchscreen
    # ID: bus 0x0003 (usb) vendor 0x1209 product 0x0001 version 0x0001
    # Size in mm: 300x200
    # Supported Events:
    # Event type 0 (EV_SYN)
    # Event type 1 (EV_KEY)
    #   Event code 330 (BTN_TOUCH)
    # Event type 3 (EV_ABS)
    #   Event code 0 (ABS_X)
    #   Event code 1 (ABS_Y)
    #   Event code 47 (ABS_MT_SLOT)
    #   Event code 53 (ABS_MT_POSITION_X)
    #   Event code 54 (ABS_MT_POSITION_Y)
    #   Event code 57 (ABS_MT_TRACKING_ID)
    # Properties:
    #    Property 1 (INPUT_PROP_DIRECT)
    name: "posebridge example touchscreen"
    id: [3, 4617, 1, 1]
    codes:
      0: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15] # EV_SYN
      1: [330] # EV_KEY
      3: [0, 1, 47, 53, 54, 57] # EV_ABS
    absinfo:
      0: [0, 3000, 0, 0, 10]
      1: [0, 2000, 0, 0, 10]
      47: [0, 9, 0, 0, 0]
      53: [0, 3000, 0, 0, 10]
      54: [0, 2000, 0, 0, 10]
      57: [0, 65535, 0, 0, 0]
    properties: [1]
  udev:
    properties:
    - ID_INPUT=1
    - ID_INPUT_TOUCHSCREEN=1
  events:
  - evdev:
    - [  0,      0,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,      0,   3,  57,       1] # EV_ABS / ABS_MT_TRACKING_ID        1
    - [  0,      0,   3,  53,    1000] # EV_ABS / ABS_MT_POSITION_X      1000
    - [  0,      0,   3,  54,    1000] # EV_ABS / ABS_MT_POSITION_Y      1000
    - [  0,      0,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,      0,   3,  57,       2] # EV_ABS / ABS_MT_TRACKING_ID        2
    - [  0,      0,   3,  53,    2000] # EV_ABS / ABS_MT_POSITION_X      2000
    - [  0,      0,   3,  54,    1000] # EV_ABS / ABS_MT_POSITION_Y      1000
    - [  0,      0,   1, 330,       1] # EV_KEY / BTN_TOUCH                 1
    - [  0,      0,   3,   0,    1000] # EV_ABS / ABS_X                  1000
    - [  0,      0,   3,   1,    1000] # EV_ABS / ABS_Y                  1000
    - [  0,      0,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0,  12000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,  12000,   3,  53,    1050] # EV_ABS / ABS_MT_POSITION_X      1050
    - [  0,  12000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,  12000,   3,  53,    1950] # EV_ABS / ABS_MT_POSITION_X      1950
    - [  0,  12000,   3,   0,    1050] # EV_ABS / ABS_X                  1050
    - [  0,  12000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0,  24000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,  24000,   3,  53,    1100] # EV_ABS / ABS_MT_POSITION_X      1100
    - [  0,  24000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,  24000,   3,  53,    1900] # EV_ABS / ABS_MT_POSITION_X      1900
    - [  0,  24000,   3,   0,    1100] # EV_ABS / ABS_X                  1100
    - [  0,  24000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0,  36000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,  36000,   3,  53,    1150] # EV_ABS / ABS_MT_POSITION_X      1150
    - [  0,  36000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,  36000,   3,  53,    1850] # EV_ABS / ABS_MT_POSITION_X      1850
    - [  0,  36000,   3,   0,    1150] # EV_ABS / ABS_X                  1150
    - [  0,  36000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0,  48000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,  48000,   3,  53,    1200] # EV_ABS / ABS_MT_POSITION_X      1200
    - [  0,  48000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,  48000,   3,  53,    1800] # EV_ABS / ABS_MT_POSITION_X      1800
    - [  0,  48000,   3,   0,    1200] # EV_ABS / ABS_X                  1200
    - [  0,  48000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0,  60000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,  60000,   3,  53,    1250] # EV_ABS / ABS_MT_POSITION_X      1250
    - [  0,  60000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,  60000,   3,  53,    1750] # EV_ABS / ABS_MT_POSITION_X      1750
    - [  0,  60000,   3,   0,    1250] # EV_ABS / ABS_X                  1250
    - [  0,  60000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0,  72000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,  72000,   3,  53,    1300] # EV_ABS / ABS_MT_POSITION_X      1300
    - [  0,  72000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,  72000,   3,  53,    1700] # EV_ABS / ABS_MT_POSITION_X      1700
    - [  0,  72000,   3,   0,    1300] # EV_ABS / ABS_X                  1300
    - [  0,  72000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0,  84000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,  84000,   3,  53,    1350] # EV_ABS / ABS_MT_POSITION_X      1350
    - [  0,  84000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,  84000,   3,  53,    1650] # EV_ABS / ABS_MT_POSITION_X      1650
    - [  0,  84000,   3,   0,    1350] # EV_ABS / ABS_X                  1350
    - [  0,  84000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0,  96000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0,  96000,   3,  53,    1400] # EV_ABS / ABS_MT_POSITION_X      1400
    - [  0,  96000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0,  96000,   3,  53,    1600] # EV_ABS / ABS_MT_POSITION_X      1600
    - [  0,  96000,   3,   0,    1400] # EV_ABS / ABS_X                  1400
    - [  0,  96000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
  - evdev:
    - [  0, 108000,   3,  47,       0] # EV_ABS / ABS_MT_SLOT               0
    - [  0, 108000,   3,  57,      -1] # EV_ABS / ABS_MT_TRACKING_ID       -1
    - [  0, 108000,   3,  47,       1] # EV_ABS / ABS_MT_SLOT               1
    - [  0, 108000,   3,  57,      -1] # EV_ABS / ABS_MT_TRACKING_ID       -1
    - [  0, 108000,   1, 330,       0] # EV_KEY / BTN_TOUCH                 0
    - [  0, 108000,   0,   0,       0] # ------------ SYN_REPORT (0) ----------
                                 # Touch device in neutral state
