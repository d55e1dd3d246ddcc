// tests/helpers/synth_annotation.h: a small ANVIL annotation and its spec
// that exercise every track type (primary, point, span, singleton,
// subdivision, subdivision of a subdivision and of a singleton), value sets,
// MultiLinks and a ReciprocalLink, a set, key poses of the default humanoid,
// and the cases EAF cannot express (an element before 0 s, one without an
// end, a backwards span, a link to a missing element). Used by the EAF
// writer and import tests.
#pragma once

namespace pb::testing {

inline constexpr const char* kSynthSpec = R"XML(<?xml version="1.0" encoding="UTF-8"?>
<annotation-spec>
  <head>
    <valuetype-def>
      <valueset name="phaseType">
        <value-el>prep</value-el>
        <value-el>stroke</value-el>
        <value-el>hold</value-el>
      </valueset>
    </valuetype-def>
  </head>
  <body>
    <track-spec name="words" type="primary">
      <attribute name="token" valuetype="String"/>
      <attribute name="lang" valuetype="String"/>
      <attribute name="refs" valuetype="MultiLink"/>
      <attribute name="pose" valuetype="TimestampedPose" skeleton="default"/>
    </track-spec>
    <group name="g">
      <track-spec name="phrase" type="span" ref="words">
        <attribute name="kind"><value-el>a</value-el><value-el>b</value-el></attribute>
      </track-spec>
      <track-spec name="check" type="singleton" ref="words">
        <attribute name="ok" valuetype="Boolean"/>
        <attribute name="note" valuetype="String"/>
      </track-spec>
      <track-spec name="phases" type="subdivision" ref="g.phrase">
        <attribute name="phase" valuetype="phaseType"/>
      </track-spec>
      <track-spec name="sub2" type="subdivision" ref="g.phases">
        <attribute name="x" valuetype="String"/>
      </track-spec>
      <track-spec name="checksub" type="subdivision" ref="g.check">
        <attribute name="x" valuetype="String"/>
      </track-spec>
    </group>
    <track-spec name="beats" type="primarypoint">
      <attribute name="i" valuetype="String"/>
    </track-spec>
    <track-spec name="beatrun" type="span" ref="beats">
      <attribute name="n" valuetype="String"/>
    </track-spec>
    <track-spec name="empty" type="primary">
      <attribute name="t" valuetype="phaseType"/>
    </track-spec>
    <track-spec name="wave" type="waveform"/>
    <set-spec name="props">
      <attribute name="name" valuetype="String"/>
      <attribute name="colour" valuetype="String"/>
      <attribute name="uses" valuetype="ReciprocalLink(refs)"/>
    </set-spec>
  </body>
</annotation-spec>
)XML";

inline constexpr const char* kSynthAnnotation = R"XML(<?xml version="1.0" encoding="UTF-8"?>
<annotation>
  <head>
    <specification src="synth-spec.xml" />
    <video src="clip one.mp4" master="true" />
  </head>
  <body>
    <track name="words" type="primary">
      <el index="0" start="1" end="1.5">
        <attribute name="token">hello</attribute>
        <attribute name="lang">en</attribute>
        <attribute name="pose">
          <pose time="1.2" frame="30">
            <joint name="l_elbow" w="0.7071067811865476" x="-0.7071067811865476" y="0" z="0" />
          </pose>
          <pose time="1.4" frame="35">
            <root x="0.1" y="0.95" z="-0.2" />
          </pose>
        </attribute>
      </el>
      <el index="1" start="1.5" end="2.25">
        <attribute name="token">world</attribute>
        <attribute name="pose">
          <pose time="1.7"><joint name="tail" w="1" x="0" y="0" z="0" /></pose>
        </attribute>
      </el>
      <el index="2" start="3" end="4">
        <attribute name="token">again</attribute>
        <attribute name="lang">de</attribute>
        <attribute name="refs">
          <value-link ref-track="g.phrase" ref-index="1" />
          <value-link ref-track="props" ref-index="0" />
          <value-link ref-track="words" ref-index="77" />
        </attribute>
      </el>
      <el index="3" start="-2" end="-1"><attribute name="token">before</attribute></el>
      <el index="4" start="5"><attribute name="token">open</attribute></el>
    </track>
    <track name="g.phrase" type="span" ref="words">
      <el index="0" start="0" end="1"><attribute name="kind">a</attribute></el>
      <el index="1" start="2" end="2"><attribute name="kind">zzz</attribute></el>
      <el index="2" start="1" end="9" />
    </track>
    <track name="g.check" type="singleton" ref="words">
      <el index="0" ref="1">
        <attribute name="ok">true</attribute>
        <attribute name="note">checked</attribute>
      </el>
      <el index="1" ref="2"><attribute name="ok">false</attribute></el>
      <el index="2" ref="2"><attribute name="ok">true</attribute></el>
    </track>
    <track name="g.phases" type="subdivision" ref="g.phrase">
      <el-group ref="0">
        <el index="0"><attribute name="phase">prep</attribute></el>
        <el index="1" start="1.6"><attribute name="phase">stroke</attribute></el>
        <el index="2" start="2"><attribute name="phase">hold</attribute></el>
      </el-group>
      <el-group ref="1">
        <el index="3" />
        <el index="4" start="3.9" />
        <el index="5" start="3.5" />
      </el-group>
    </track>
    <track name="g.sub2" type="subdivision" ref="g.phases">
      <el-group ref="1">
        <el index="0"><attribute name="x">s1</attribute></el>
        <el index="1" start="1.8"><attribute name="x">s2</attribute></el>
      </el-group>
    </track>
    <track name="g.checksub" type="subdivision" ref="g.check">
      <el-group ref="0">
        <el index="0" />
        <el index="1" start="1.9" />
      </el-group>
    </track>
    <track name="beats" type="primarypoint">
      <el index="0" time="0.5"><attribute name="i">x</attribute></el>
      <el index="1" time="2.0004" />
      <el index="2" time="2.9996" />
    </track>
    <track name="beatrun" type="span" ref="beats">
      <el index="0" start="0" end="2"><attribute name="n">run</attribute></el>
    </track>
    <set name="props">
      <el index="0">
        <attribute name="name">cup</attribute>
        <attribute name="colour">red</attribute>
        <attribute name="uses"><value-link ref-track="words" ref-index="2" /></attribute>
      </el>
      <el index="1"><attribute name="name">spoon</attribute></el>
    </set>
  </body>
</annotation>
)XML";

}  // namespace pb::testing
