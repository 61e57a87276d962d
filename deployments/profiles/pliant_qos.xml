<?xml version="1.0" encoding="UTF-8" ?>
<!--
  pliant QoS profiles (ordinary Fast DDS 2.9 XML profiles).

  Every component participant uses "pliant_participant": shared memory first (segment of
  32 MiB so that full-resolution camera frames, 1936x1456x3 = 8.5 MB, fit without the
  3x slow-down the default 512 KiB segment causes), then UDPv4 for other hosts.
  The 32 MiB is a ceiling: a component's participant gets a segment sized for what it writes
  (four of its largest output samples, at least 2 MiB; the camera keeps 32 MiB), the launcher
  2 MiB, because Fast DDS 2.9 zeroes the whole segment at start (about 50 ms of CPU per process
  at 32 MiB: runtime::DdsOptions::shm_segment_size, $PLIANT_SHM_SEGMENT_SIZE, README).

  pliant.type_information (a property of each participant profile, read by the runtime,
  components/runtime/src/dds.cpp): "off" (the default, also when absent) announces no XTypes
  TypeInformation in discovery, because Cyclone DDS 0.10 cannot parse Fast DDS 2.9's and drops
  every endpoint that carries one; the complete TypeObjects are still announced, and
  `pliant topic echo` decodes from its own registry. "announce" is Fast DDS's default: only for
  Fast DDS-only systems whose tools look types up by TypeInformation (README, "Interoperability").

  pliant.system_type_objects (read by the runtime too): "off" (the default, also when absent)
  announces no TypeObject for the framework's own types (pliant::system, the pliant/* topics):
  Fast DDS 2.9 builds a DynamicType from every TypeObject every peer announces, and with six
  system endpoints per component that was about a third of the CPU a 40-process launch costs
  its components (tests/bench/launch_bench.cpp). The project's types keep announcing theirs; the pliant tools
  decode pliant/* from their own registry. "announce": the system types announce theirs too.

  Writer/reader profiles are named by intent; a deployment picks one per port with
  qos="...". All profiles set explicit ResourceLimits: Fast DDS 2.9 defaults to
  max_instances = 10, too few for keyed topics such as pliant/status.

  allocated_samples (what a history preallocates; it grows on demand up to max_samples): Fast
  DDS 2.9's default is 100 (capped at depth x max_instances), each a payload of the type's
  maximum serialised size, allocated and zeroed when the endpoint is created. For the
  framework's own unbounded types that is 100 x 183 KB (ParameterReply, "reliable"), 100 x 108 KB
  (ComponentStatus, "latched") and 100 x 54 KB (TaskResult): ~34 MB written per component
  process before it does anything, about 40 ms of CPU each (docs/performance.md, "Launch").
  So: latched 1 (depth 1), reliable 4; "large" keeps its own 2. The other profiles carry no
  large framework type (sensor: the 316 B clock) and keep Fast DDS's default.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>pliant_shm</transport_id>
        <type>SHM</type>
        <segment_size>33554432</segment_size>
        <maxMessageSize>16777216</maxMessageSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>pliant_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <!-- Discovery of the "shm" participant: UDPv4 on the loopback interface only, so nothing
           of it leaves the host. -->
      <transport_descriptor>
        <transport_id>pliant_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="pliant_participant" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>pliant_shm</transport_id>
          <transport_id>pliant_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
            <!-- Discovery server mode only (pliant launch --discovery-server; simple discovery
                 ignores it): a client resends its announcement to the server this often until
                 the server answered, and Fast DDS 2.9 runs a server's routine at the same
                 period. Its default, 450 ms, made a 40-process launch wait for discovery
                 rather than CPU (docs/performance.md, "Launch"). -->
            <clientAnnouncementPeriod><sec>0</sec><nanosec>50000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
        <propertiesPolicy>
          <properties>
            <property><name>pliant.type_information</name><value>off</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>

    <!-- PLIANT_TRANSPORT=shm / udp (runtime::DdsOptions::transport): the same participant with
         one transport. With both, Fast DDS 2.9 sends every same-host sample over shared memory
         AND UDP (the reader drops the second copy): one transport takes about a quarter less
         CPU in a one-host deployment (README, "Transports"). "udp" is discovered by everyone.
         "shm" keeps user data on shared memory only, but runs discovery (the builtin SPDP/SEDP
         traffic) over UDPv4 on loopback: over Fast DDS 2.9's one shared-memory multicast port,
         respawns after a kill -9 stopped being discovered (README, Known issues). Fast DDS 2.9's
         XML has no shared-memory locator, so the runtime sets the user-data locator from the
         property pliant.user_data_transport (components/runtime/src/dds.cpp). -->
    <participant profile_name="pliant_participant_shm">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>pliant_shm</transport_id>
          <transport_id>pliant_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <!-- Port 0: Fast DDS's well-known ports of the domain (and participant id). -->
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address><port>0</port></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <metatrafficMulticastLocatorList>
            <locator><udpv4><address>239.255.0.1</address><port>0</port></udpv4></locator>
          </metatrafficMulticastLocatorList>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
            <!-- Discovery server mode only (pliant launch --discovery-server; simple discovery
                 ignores it): a client resends its announcement to the server this often until
                 the server answered, and Fast DDS 2.9 runs a server's routine at the same
                 period. Its default, 450 ms, made a 40-process launch wait for discovery
                 rather than CPU (docs/performance.md, "Launch"). -->
            <clientAnnouncementPeriod><sec>0</sec><nanosec>50000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
        <propertiesPolicy>
          <properties>
            <property><name>pliant.type_information</name><value>off</value></property>
            <property><name>pliant.user_data_transport</name><value>shm</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>

    <participant profile_name="pliant_participant_udp">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>pliant_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>10</count>
              <period><sec>0</sec><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
            <!-- Discovery server mode only (pliant launch --discovery-server; simple discovery
                 ignores it): a client resends its announcement to the server this often until
                 the server answered, and Fast DDS 2.9 runs a server's routine at the same
                 period. Its default, 450 ms, made a 40-process launch wait for discovery
                 rather than CPU (docs/performance.md, "Launch"). -->
            <clientAnnouncementPeriod><sec>0</sec><nanosec>50000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
        <propertiesPolicy>
          <properties>
            <property><name>pliant.type_information</name><value>off</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>

    <!-- Command streams of many writers into one reader, each writer at a fixed rate (the dough
         bench's n arm torque streams, one writer per controller): best effort, as `sensor`,
         but a reader history deep enough for one sample of every writer at an instant (a
         keyless topic keeps one history for all its writers: `sensor`'s depth 5 would keep 5
         of 36). A reliable writer per stream costs its heartbeat and NACK-suppression timers on
         the participant's event thread at every write (36 writers in one container: a sixth
         of its CPU, docs/dough.md "Speed"), and repairs a loss only at the next heartbeat
         (3 s), later than the receiver's own stale-command watchdog. -->
    <data_writer profile_name="command_stream">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>500</max_samples><max_instances>100</max_instances>
          <max_samples_per_instance>5</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="command_stream">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2560</max_samples><max_instances>10</max_instances>
          <max_samples_per_instance>256</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <!-- Streams where only the newest sample matters (tracker, camera, estimates). -->
    <data_writer profile_name="sensor">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>500</max_samples><max_instances>100</max_instances>
          <max_samples_per_instance>5</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="sensor">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>500</max_samples><max_instances>100</max_instances>
          <max_samples_per_instance>5</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>

    <!-- Every sample must arrive, in order (commands, calibration points, test streams).
         Latency (docs/performance.md): SYNCHRONOUS publication (the sample leaves on the
         writer's thread, no flow-controller thread hop) and a nack-suppression window of 5 ms.
         Fast DDS 2.9's default window is 0: every write then arms the reader proxy's
         suppression timer, which fires at once on the participant's event thread, and that
         thread's wake-up and its contention for the writer's lock sat on the critical path of
         every sample: half of the 16 B round trip (104 -> 54 us p50 in one run, as fast as
         best effort). With 5 ms the timer is armed at most once per 5 ms per reader. What the
         window delays: a NACK for a sample sent less than 5 ms before it is ignored, and that
         sample is repaired at the next heartbeat instead (heartbeatPeriod 3 s, as before; a
         lost sample on one host waited for a heartbeat already, since the reader NACKs on
         heartbeats). Data sharing stays off: for small bounded types it was not faster than
         the shared-memory transport (docs/performance.md). -->
    <data_writer profile_name="reliable" is_default_profile="true">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>10000</max_samples><max_instances>100</max_instances>
          <max_samples_per_instance>100</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <nackSupressionDuration><sec>0</sec><nanosec>5000000</nanosec></nackSupressionDuration>
      </times>
    </data_writer>
    <data_reader profile_name="reliable" is_default_profile="true">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>10000</max_samples><max_instances>100</max_instances>
          <max_samples_per_instance>100</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>

    <!-- Latched state: late joiners get the last sample per instance (status, results, stop). -->
    <data_writer profile_name="latched">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1000</max_samples><max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="latched">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1000</max_samples><max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>

    <!-- Images and meshes: newest only. Between processes on one host they go by data sharing:
         the reader reads the sample from the writer's pool in shared memory (one serialisation,
         one deserialisation, no transport), which needs a bounded type (sensing::Image is) and a
         preallocated memory policy (PREALLOCATED_WITH_REALLOC is taken as PREALLOCATED for
         bounded types and still lets unbounded ones grow). Without it Fast DDS 2.9 cuts every
         sample to the smallest transport limit of the participant (UDP's 64 KB) even over shared
         memory: a 2.8 MB frame took 3.5 ms instead of 0.2 ms (p50) to reach a reader
         (docs/dlo_shape_servo.md section 7).
         Readers on other hosts, and readers of unbounded types (the `pliant topic` tools),
         still receive over the transports (32 MiB SHM segment, UDPv4).
         Pool: max_samples + extra_samples slots of the type's maximum size (4 x 9.4 MB in
         /dev/shm per writer). Should a slot ever be held by a reader that does not take it, the
         write waits at most max_blocking_time (2 ms), never longer. Measured: with the contour
         extractor SIGSTOPped for 5 s, the camera went on at 30.0 Hz for the other readers. -->
    <data_writer profile_name="large">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples><extra_samples>2</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
          <max_blocking_time><sec>0</sec><nanosec>2000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="large">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
