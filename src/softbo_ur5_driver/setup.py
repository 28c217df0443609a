import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'softbo_ur5_driver'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*')),
        # MuJoCo models of the simulated backend (files only; sub-folders need their own entry).
        ('share/' + package_name + '/models', [f for f in glob('models/*') if os.path.isfile(f)]),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='softbo developers',
    maintainer_email='softbo@example.com',
    description='U-path geometry and exact trapezoidal timing, URScript generation, the driver node with its urscript (real UR5) and mujoco (simulated) backends, a fake UR controller and the plan dry-run tool.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'driver = softbo_ur5_driver.driver_node:main',
            'plan = softbo_ur5_driver.plan:main',
            'fake_controller = softbo_ur5_driver.fake_controller:main',
            'check_robot = softbo_ur5_driver.check_robot:main',
        ],
    },
)
