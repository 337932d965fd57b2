"""colcon (ament_python) build script of robot_3r_description; pip users install the root pyproject instead."""
import os

from setuptools import find_packages, setup

PACKAGE = 'robot_3r_description'


def _tree(top):
    """(share dir, files) pairs for every folder under ``top``."""
    return [
        (os.path.join('share', PACKAGE, root), [os.path.join(root, f) for f in files])
        for root, _dirs, files in os.walk(top) if files
    ]


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ] + _tree('urdf') + _tree('config') + _tree('scenes') + _tree('rviz'),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='robot_3r maintainers',
    maintainer_email='maintainers@robot3r.dev',
    description='The world model of the 3R arm: URDF, scene files, joint limits and RViz configs; Python loader, batched forward kinematics, IK, the collision checker and box distance, edge discretisation, the cubic/quintic polynomials a JointTrajectory is interpolated with, scene/marker conversions and safe angle-expression parsing.',
    license='MIT',
    extras_require={'test': ['pytest']},
    # The publishers of what this package describes; they start behind the start-up guard
    # (robot_3r_description/startup.py), as every executable.
    entry_points={
        'console_scripts': [
            'simple_obstacle_publisher = robot_3r_description.startup:node.robot_3r_description.nodes.obstacle_publisher',
            'robot_geom_publisher = robot_3r_description.startup:node.robot_3r_description.nodes.robot_geom_publisher',
        ],
    },
)
