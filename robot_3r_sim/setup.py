"""colcon (ament_python) build script of robot_3r_sim; pip users install the root pyproject instead."""
import os

from setuptools import find_packages, setup

PACKAGE = 'robot_3r_sim'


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
    # The TypeScript MCAP checker that robot_3r_record --check runs with node.
    package_data={PACKAGE + '.tools': ['mcap_check.cjs']},
    data_files=[
        # Also register the lab's package name robot_3r_bringup, so that the manual's
        # `ros2 launch robot_3r_bringup robot_3r_bringup.launch.py ...` works unchanged.
        ('share/ament_index/resource_index/packages',
         ['resource/' + PACKAGE, 'resource/robot_3r_bringup']),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/robot_3r_bringup/launch', ['launch/robot_3r_bringup.launch.py']),
    ] + _tree('launch'),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='robot_3r maintainers',
    maintainer_email='maintainers@robot3r.dev',
    description='Kinematic 3R simulator serving FollowJointTrajectory, bringup, MCAP recorder and renderer.',
    license='MIT',
    extras_require={'test': ['pytest']},
    # Every executable starts behind the start-up guard (robot_3r_description/startup.py).
    entry_points={
        'console_scripts': [
            'robot_3r_sim = robot_3r_description.startup:node.robot_3r_sim.sim_node',
            'robot_3r_bringup = robot_3r_description.startup:node.robot_3r_sim.bringup.stack',
            'robot_3r_record = robot_3r_description.startup:node.robot_3r_sim.tools.recorder',
            'robot_3r_render = robot_3r_description.startup:tool.robot_3r_sim.tools.render',
        ],
    },
)
