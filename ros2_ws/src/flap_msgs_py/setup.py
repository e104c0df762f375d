from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'flap_msgs_py'


def _files(pattern):
    """Files matching pattern (relative to this folder), for data_files."""
    return sorted(f for f in glob(pattern, recursive=True) if os.path.isfile(f))


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', _files('launch/*.launch.py')),
        # config/ is a link to the repository's config folder: one source of truth.
        ('share/' + package_name + '/config', _files('config/*.yaml')),
        ('share/' + package_name + '/config/graphs', _files('config/graphs/*.yaml')),
        ('share/' + package_name + '/config/geometry', _files('config/geometry/*')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='flap stack developers',
    maintainer_email='flap-stack@example.org',
    description='Interface contract of the flapping-wing stack: topic names, QoS, frames, joint names, conversions, config loading, shared math, CDR codecs, graph launcher, MCAP bag writer/reader and the recorder node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder_node = flap_msgs_py.recorder_node:main',
            'talker = flap_msgs_py.talker_node:main',
        ],
    },
)
