"""colcon (ament_python) build script of robot_3r_trajectory; pip users install the root pyproject instead."""

from setuptools import find_packages, setup

PACKAGE = 'robot_3r_trajectory'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='robot_3r maintainers',
    maintainer_email='maintainers@robot3r.dev',
    description='Via-point trajectories (on the polynomial segments of robot_3r_description) and the via_point_trajectory node.',
    license='MIT',
    extras_require={'test': ['pytest']},
    # Every executable starts behind the start-up guard (robot_3r_description/startup.py).
    entry_points={
        'console_scripts': [
            'via_point_trajectory = robot_3r_description.startup:node.robot_3r_trajectory.via_point_node',
        ],
    },
)
