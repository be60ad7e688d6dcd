# rosdep keys of amos-ros that ros/rosdistro does not define (yet): pip installs of the pins
# in requirements.txt. Add this file to rosdep's sources once:
#   echo "yaml file://$PWD/rosdep/amos.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-amos.list
#   rosdep update
python3-imageio-ffmpeg-pip:
  debian:
    pip:
      packages: [imageio-ffmpeg]
  ubuntu:
    pip:
      packages: [imageio-ffmpeg]
python3-distributed-pip:
  debian:
    pip:
      packages: [distributed]
  ubuntu:
    pip:
      packages: [distributed]
python3-dynamixel-sdk-pip:
  debian:
    pip:
      packages: [dynamixel-sdk]
  ubuntu:
    pip:
      packages: [dynamixel-sdk]
