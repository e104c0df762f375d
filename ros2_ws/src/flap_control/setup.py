from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'flap_control'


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
    description='Flight control: angular-rate filter, ESO, SO(3) attitude controllers, trajectory controllers, differential tracker, allocation, reference tasks and their nodes.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'filter_node = flap_control.nodes.filter_node:main',
            'eso_node = flap_control.nodes.eso_node:main',
            'reference_node = flap_control.nodes.reference_node:main',
            'trajectory_node = flap_control.nodes.trajectory_node:main',
            'attitude_node = flap_control.nodes.attitude_node:main',
            'control_node = flap_control.nodes.control_node:main',
        ],
    },
)
